file(GLOB ROBUSTLAB_CONTROLLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# The law of each controller as its header states it (src/law_text.cpp reads it).
file(GLOB ROBUSTLAB_CONTROLLER_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/robustlab/controllers/*.hpp)
set(ROBUSTLAB_LAW_TEXT ${CMAKE_CURRENT_BINARY_DIR}/generated/law_headers.inc)
string(REPLACE ";" "|" ROBUSTLAB_LAW_HEADER_ARG "${ROBUSTLAB_CONTROLLER_HEADERS}")
add_custom_command(OUTPUT ${ROBUSTLAB_LAW_TEXT}
  COMMAND ${CMAKE_COMMAND} -DOUT=${ROBUSTLAB_LAW_TEXT} "-DHEADERS=${ROBUSTLAB_LAW_HEADER_ARG}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/law_text.cmake
  DEPENDS ${ROBUSTLAB_CONTROLLER_HEADERS} ${CMAKE_CURRENT_SOURCE_DIR}/law_text.cmake
  COMMENT "Embedding the controllers' laws from their headers" VERBATIM)
add_library(robustlab_controllers ${ROBUSTLAB_CONTROLLER_SOURCES} ${ROBUSTLAB_LAW_TEXT})
add_library(robustlab::controllers ALIAS robustlab_controllers)
target_include_directories(robustlab_controllers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(robustlab_controllers PUBLIC robustlab_sim PRIVATE robustlab_warnings)
