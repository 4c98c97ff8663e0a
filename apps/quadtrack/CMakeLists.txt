add_executable(quadtrack main.cpp reproduce.cpp hinf_commands.cpp compare.cpp sweep.cpp sensitivity.cpp campaign.cpp firmware.cpp files.cpp)
target_link_libraries(quadtrack PRIVATE qt_io qt_l2gain CLI11::CLI11)
if(QUADTRACK_PCH)
  target_precompile_headers(quadtrack PRIVATE ${QUADTRACK_PCH_HEADERS})  # its own: an executable is -fPIE, the libraries -fPIC
endif()

# The binary finds the shipped scenarios and figure tools at <bin>/../share/quadtrack (or
# $QUADTRACK_DATA_DIR), never through a compiled-in source path. The build tree mirrors the installed
# layout with links, so build/bin/quadtrack works in place.
include(GNUInstallDirs)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/quadtrack)
foreach(dir scenarios tools)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${dir} ${CMAKE_BINARY_DIR}/share/quadtrack/${dir} SYMBOLIC)
endforeach()
install(TARGETS quadtrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios ${PROJECT_SOURCE_DIR}/tools
        DESTINATION ${CMAKE_INSTALL_DATADIR}/quadtrack)
