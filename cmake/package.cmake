# SPDX-License-Identifier: Apache-2.0
# package.cmake — Debian packages with CPack (`cpack -G DEB` in the build directory, or
# scripts/package.sh): one package per install component.
#   kinematics-server   the server, its systemd unit, sample skeletons
#   kinematics-cli      the command-line client
#   libkinematics-dev   headers, static libraries, the CMake package, pkg-config, the .proto files
# Runtime dependencies of the programs come from dpkg-shlibdeps; the -dev package depends on
# the -dev packages its CMake config finds.
set(CPACK_PACKAGE_NAME kinematics)
set(CPACK_PACKAGE_VENDOR "kinematics project")
set(CPACK_PACKAGE_CONTACT "kinematics maintainers <maintainers@kinematics.invalid>")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY ${PROJECT_DESCRIPTION})
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL server cli dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS OFF)

set(CPACK_DEBIAN_SERVER_PACKAGE_NAME kinematics-server)
set(CPACK_DEBIAN_SERVER_PACKAGE_SECTION net)
set(CPACK_COMPONENT_SERVER_DESCRIPTION
    "gRPC service for forward kinematics, Jacobians and inverse kinematics\n"
    " kinematics-server answers kinematics.v1.Kinematics calls (FK, geometric Jacobians, IK,\n"
    " interpolation, motion clips) for robots and characters given as URDF, BVH or messages.\n"
    " A hardened systemd unit runs it on 127.0.0.1:50051.")
set(CPACK_DEBIAN_SERVER_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/packaging/debian/postinst ${PROJECT_SOURCE_DIR}/packaging/debian/prerm
    ${PROJECT_SOURCE_DIR}/packaging/debian/postrm)
set(CPACK_DEBIAN_SERVER_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_SERVER_PACKAGE_SUGGESTS kinematics-cli)

set(CPACK_DEBIAN_CLI_PACKAGE_NAME kinematics-cli)
set(CPACK_DEBIAN_CLI_PACKAGE_SECTION net)
set(CPACK_COMPONENT_CLI_DESCRIPTION
    "command-line client of the kinematics gRPC service\n"
    " kinematics-cli registers skeletons and asks a kinematics-server for FK, Jacobians, IK and\n"
    " motion edits, printing JSON or tables.")

set(CPACK_DEBIAN_DEV_PACKAGE_NAME libkinematics-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_COMPONENT_DEV_DESCRIPTION
    "kinematics library and C++ client (development files)\n"
    " Static libraries, headers, the CMake package (find_package(kinematics): kinematics::kin,\n"
    " kinematics::client, kinematics::proto), a pkg-config file and the kinematics.v1 .proto files.")
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "libeigen3-dev (>= 3.4), libabsl-dev, liburdfdom-dev, libconsole-bridge-dev, libtinyxml-dev, libgrpc++-dev, libprotobuf-dev, protobuf-compiler, protobuf-compiler-grpc")
include(CPack)
