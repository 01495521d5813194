# SPDX-License-Identifier: Apache-2.0
# install.cmake — what `cmake --install` puts where, the exported CMake package, the pkg-config
# file and the Debian packages (CPack). Included at the end of the top-level CMakeLists.txt.
#
# Layout under the prefix (GNUInstallDirs; /usr on Debian: lib/x86_64-linux-gnu):
#   include/kinematics/*.h, ik/*.h, version.h  the library (kinematics::kin, kinematics::base)
#   include/kinematics/client.h                the client library (kinematics::client)
#   include/kinematics/proto/...               generated messages and stubs (kinematics::proto)
#   lib/libkinematics{,_base,_client,_proto}.a static libraries, position-independent
#   lib/cmake/kinematics/                      find_package(kinematics CONFIG)
#   lib/pkgconfig/kinematics.pc                the library for non-CMake builds
#   share/kinematics/proto/                    the .proto files (the contract, for other languages)
#   bin/kinematics-server, bin/kinematics-cli  the programs
#   share/kinematics/samples/                  sample skeletons (the server package preloads them)
#   lib/systemd/system/kinematics-server.service
#
# Static libraries, on purpose: the C++ API passes Eigen types, absl::Span and inline templates,
# whose ABI follows the compiler flags (alignment, -march) of each build; static archives built
# with the consumer's toolchain in mind keep a 1.x library free of SONAME promises it could not
# keep. The programs link them too, so the packages carry no libkinematics.so to version.
include(CMakePackageConfigHelpers)

set(KIN_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/kinematics)
set(kin_export_targets kin_base kin_lib)
if(KIN_BUILD_SERVICE)
  list(APPEND kin_export_targets kin_proto kin_client)
endif()

install(TARGETS ${kin_export_targets} EXPORT kinematicsTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/lib/kinematics DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT dev FILES_MATCHING PATTERN "*.h")
install(FILES ${KIN_GENERATED_DIR}/kinematics/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kinematics COMPONENT dev)
install(EXPORT kinematicsTargets NAMESPACE kinematics:: DESTINATION ${KIN_CMAKE_DIR}
        COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/kinematicsConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/kinematicsConfig.cmake
                              INSTALL_DESTINATION ${KIN_CMAKE_DIR}
                              PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/kinematicsConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/kinematicsConfig.cmake
              ${PROJECT_BINARY_DIR}/kinematicsConfigVersion.cmake
        DESTINATION ${KIN_CMAKE_DIR} COMPONENT dev)
file(RELATIVE_PATH KIN_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(${PROJECT_SOURCE_DIR}/cmake/kinematics.pc.in ${PROJECT_BINARY_DIR}/kinematics.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/kinematics.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT dev)

if(KIN_BUILD_SERVICE)
  install(FILES ${PROJECT_SOURCE_DIR}/client/include/kinematics/client.h
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kinematics COMPONENT dev)
  foreach(header ${KIN_PROTO_HEADERS})
    file(RELATIVE_PATH rel ${PROJECT_BINARY_DIR}/proto ${header})
    get_filename_component(rel_dir ${rel} DIRECTORY)
    install(FILES ${header} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kinematics/proto/${rel_dir}
            COMPONENT dev)
  endforeach()
  foreach(proto ${KIN_PROTO_FILES})
    get_filename_component(rel_dir ${proto} DIRECTORY)
    install(FILES ${PROJECT_SOURCE_DIR}/proto/${proto}
            DESTINATION ${CMAKE_INSTALL_DATADIR}/kinematics/proto/${rel_dir} COMPONENT dev)
  endforeach()
  install(TARGETS kinematics-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)
  install(TARGETS kinematics-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/docker/skeletons/
          DESTINATION ${CMAKE_INSTALL_DATADIR}/kinematics/samples COMPONENT server)
  # The browser viewer (web/viewer/dist is built with npm and committed): what
  # --http_static_dir=auto serves at / on the HTTP port.
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/viewer/dist/
          DESTINATION ${CMAKE_INSTALL_DATADIR}/kinematics/viewer COMPONENT server)
  # The unit names the installed binary and samples under the prefix of the install itself
  # (`cmake --install --prefix P`, or /usr when CPack builds the .deb), so it is written at
  # install time; it goes to PREFIX/lib/systemd/system (/usr/lib/systemd/system on Debian).
  install(CODE "
    set(KIN_SERVER_BINARY \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/kinematics-server\")
    set(KIN_SAMPLES_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/kinematics/samples\")
    configure_file(\"${PROJECT_SOURCE_DIR}/packaging/kinematics-server.service.in\"
                   \"${PROJECT_BINARY_DIR}/kinematics-server.service\" @ONLY)"
    COMPONENT server)
  install(FILES ${PROJECT_BINARY_DIR}/kinematics-server.service
          DESTINATION lib/systemd/system COMPONENT server)
endif()
# Debian's copyright file in every package.
foreach(component dev server cli)
  set(package_dir libkinematics-dev)
  if(component STREQUAL "server")
    set(package_dir kinematics-server)
  elseif(component STREQUAL "cli")
    set(package_dir kinematics-cli)
  endif()
  install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/${package_dir}
          RENAME copyright COMPONENT ${component})
endforeach()

include(${PROJECT_SOURCE_DIR}/cmake/package.cmake)
