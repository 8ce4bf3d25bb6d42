# The bottom layer: constants, integer mixing and invariant checks (header-only). It includes
# nothing of the project; every other module may include it.
add_library(cellar_base INTERFACE)
target_include_directories(cellar_base INTERFACE ${PROJECT_SOURCE_DIR})
