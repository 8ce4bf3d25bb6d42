# The bottom layer: constants, integer mixing and invariant checks (header-only). It includes
# nothing of the project; every other module may include it.
add_library(cellar_base INTERFACE)
cellar_module_includes(base)
target_include_directories(cellar_base INTERFACE ${CELLAR_INCLUDE_ROOT}/public/base)
