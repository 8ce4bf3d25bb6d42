// Clang's thread-safety attributes, as macros: state a mutex guards is declared
// CELLAR_GUARDED_BY(mutex), and clang's -Wthread-safety checks that every access holds it. Other
// compilers see nothing (the macros expand to nothing). The one annotated mutex is Mutex
// (engine/mutex.h): std::mutex carries no attribute in libstdc++.
#pragma once

#if defined(__clang__)
#define CELLAR_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define CELLAR_THREAD_ANNOTATION(x)
#endif

// A type that is a lock ("mutex").
#define CELLAR_CAPABILITY(x) CELLAR_THREAD_ANNOTATION(capability(x))
// An RAII type that holds a lock from its constructor to its destructor.
#define CELLAR_SCOPED_CAPABILITY CELLAR_THREAD_ANNOTATION(scoped_lockable)
// A member read or written only with `x` held.
#define CELLAR_GUARDED_BY(x) CELLAR_THREAD_ANNOTATION(guarded_by(x))
// A pointer member whose pointee is read or written only with `x` held.
#define CELLAR_PT_GUARDED_BY(x) CELLAR_THREAD_ANNOTATION(pt_guarded_by(x))
// A function called only with the locks held (and which leaves them held).
#define CELLAR_REQUIRES(...) CELLAR_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
// A function called only without the locks (it takes them itself).
#define CELLAR_EXCLUDES(...) CELLAR_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
// A function that takes the locks and returns holding them.
#define CELLAR_ACQUIRE(...) CELLAR_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
// A function that releases the locks held on entry.
#define CELLAR_RELEASE(...) CELLAR_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
// Turns the analysis off in one function (say why beside it).
#define CELLAR_NO_THREAD_SAFETY_ANALYSIS CELLAR_THREAD_ANNOTATION(no_thread_safety_analysis)
