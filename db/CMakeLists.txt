pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
# One file per store: runs and their series (database.cpp), the schema
# (migrations.cpp), the SQLite helpers (sqlite.cpp), compressed series (series.cpp, zstd);
# each feature adds its own.
add_library(robustlab_db
  src/sqlite.cpp
  src/migrations.cpp
  src/series.cpp
  src/instance_lock.cpp
  src/database.cpp
  src/studies.cpp
  src/history.cpp
  src/exercises.cpp
)
add_library(robustlab::db ALIAS robustlab_db)
target_include_directories(robustlab_db PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(robustlab_db PUBLIC robustlab_lab nlohmann_json::nlohmann_json PkgConfig::SQLITE3 PRIVATE PkgConfig::ZSTD robustlab_warnings)
