# labd tests: the server as a subprocess on a free port, over real sockets.
robustlab_test(test_server SOURCES test_labd.cpp test_labd_hardware.cpp test_labd_hardware_tracking.cpp test_labd_history.cpp test_routes.cpp LIBS robustlab_db robustlab_server)
target_compile_definitions(test_server PRIVATE LABD_PATH="$<TARGET_FILE:labd>" LABCTL_PATH="$<TARGET_FILE:labctl>")
add_dependencies(test_server labd labctl)
