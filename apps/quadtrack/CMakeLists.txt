add_executable(quadtrack main.cpp reproduce.cpp hinf_commands.cpp compare.cpp sweep.cpp)
target_link_libraries(quadtrack PRIVATE qt_io CLI11::CLI11)
target_compile_definitions(quadtrack PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
