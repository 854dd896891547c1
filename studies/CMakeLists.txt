find_package(Threads REQUIRED)
# NLopt (Debian libnlopt-cxx-dev) for labctl tune.
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt_cxx)
add_library(robustlab_studies
  src/study.cpp
  src/study_axes.cpp
  src/dimension.cpp
  src/sampling.cpp
  src/design.cpp
  src/evaluate.cpp
  src/runner.cpp
  src/export.cpp
  src/tune.cpp
  src/slurm.cpp
)
add_library(robustlab::studies ALIAS robustlab_studies)
target_include_directories(robustlab_studies PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(robustlab_studies PUBLIC robustlab_db robustlab_lab nlohmann_json::nlohmann_json Threads::Threads
                      PRIVATE PkgConfig::NLOPT robustlab_warnings)
