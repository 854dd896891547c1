# The database library on its own: schema migrations, stores.
file(GLOB ROBUSTLAB_DB_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# zstd: the series test writes chunks the way the first codec did, to check they still decode.
robustlab_test(test_db SOURCES ${ROBUSTLAB_DB_TESTS} LIBS robustlab_db zstd)
