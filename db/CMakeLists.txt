pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
# One file per store: runs and their series (database.cpp), the schema
# (migrations.cpp), the SQLite helpers (sqlite.cpp), compressed series (series_codec.cpp: values, zstd; series_relations.cpp: relations
# and declared rules; series_regression.cpp: linear predictions from other channels; series.cpp: reads and writes);
# each feature adds its own: accounts (users, classes), sessions and tokens,
# credentials (libsodium), audit, bookings.
add_library(robustlab_db
  src/sqlite.cpp
  src/migrations.cpp
  src/series.cpp
  src/series_codec.cpp
  src/series_relations.cpp
  src/series_regression.cpp
  src/instance_lock.cpp
  src/database.cpp
  src/credentials.cpp
  src/accounts.cpp
  src/sessions.cpp
  src/audit.cpp
  src/bookings.cpp
  src/studies.cpp
  src/history.cpp
  src/exercises.cpp
)
add_library(robustlab::db ALIAS robustlab_db)
target_include_directories(robustlab_db PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(robustlab_db PUBLIC robustlab_lab nlohmann_json::nlohmann_json PkgConfig::SQLITE3 PRIVATE PkgConfig::ZSTD PkgConfig::SODIUM Eigen3::Eigen robustlab_warnings)
# The series rules (a filtered difference, row times) and predictions are recomputed on read:
# plain IEEE multiplies and adds, never fused, so every build reads them alike.
set_source_files_properties(src/series_relations.cpp src/series_regression.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
