# SPDX-License-Identifier: Apache-2.0
# Install rules and the Debian package (CPack DEB) of the box: the `pirouette`
# binary, /etc/pirouette (firmware config, rig), the systemd unit, udev rules,
# the systemd-networkd file for can0, sysusers/tmpfiles entries, the DBC and
# the docs. `toolchain/package.sh` builds one .deb per architecture from the
# box presets (box-amd64, aarch64, armhf); docs/deployment.md installs it.
include(GNUInstallDirs)
set(_pkg ${PROJECT_SOURCE_DIR}/packaging)

# The one bitrate of the pose bus comes from the DBC (BA_ "Baudrate" N;).
file(STRINGS ${PROJECT_SOURCE_DIR}/config/can/pirouette.dbc _baud REGEX "^BA_ \"Baudrate\" [0-9]+;")
if(NOT _baud MATCHES "^BA_ \"Baudrate\" ([0-9]+)[^0-9]*$")
  message(FATAL_ERROR "config/can/pirouette.dbc: expected one line BA_ \"Baudrate\" <bit/s>;")
endif()
set(PIROUETTE_CAN_BITRATE ${CMAKE_MATCH_1})
configure_file(${_pkg}/80-pirouette-can.network.in ${CMAKE_BINARY_DIR}/packaging/80-pirouette-can.network @ONLY)

install(TARGETS pirouette RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT box)
install(FILES ${_pkg}/firmware.yaml DESTINATION /etc/pirouette COMPONENT box)
install(FILES ${PROJECT_SOURCE_DIR}/config/rigs/sim4.yaml DESTINATION /etc/pirouette RENAME rig.yaml COMPONENT box)
install(FILES ${_pkg}/pirouette.service DESTINATION lib/systemd/system COMPONENT box)
install(FILES ${_pkg}/60-pirouette.rules DESTINATION lib/udev/rules.d COMPONENT box)
install(FILES ${CMAKE_BINARY_DIR}/packaging/80-pirouette-can.network DESTINATION lib/systemd/network COMPONENT box)
install(FILES ${_pkg}/pirouette.sysusers DESTINATION lib/sysusers.d RENAME pirouette.conf COMPONENT box)
install(FILES ${_pkg}/pirouette.tmpfiles DESTINATION lib/tmpfiles.d RENAME pirouette.conf COMPONENT box)
install(FILES ${PROJECT_SOURCE_DIR}/config/can/pirouette.dbc DESTINATION ${CMAKE_INSTALL_DATADIR}/pirouette COMPONENT box)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/rigs ${PROJECT_SOURCE_DIR}/config/firmware
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pirouette/examples COMPONENT box)
install(FILES ${PROJECT_SOURCE_DIR}/docs/deployment.md ${PROJECT_SOURCE_DIR}/docs/hardware.md
              ${PROJECT_SOURCE_DIR}/docs/firmware.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT box)

# Debian architecture of the target (the cross toolchain files set the processor).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(_arch arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
  set(_arch armhf)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_arch amd64)
else()
  set(_arch ${CMAKE_SYSTEM_PROCESSOR})
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME pirouette)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "Pirouette maintainers <pirouette@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "markerless multi-camera body tracker (kiosk appliance firmware)")
set(CPACK_PACKAGE_DESCRIPTION "Tracks a person's whole body in real time from synchronised cameras (back-constrained GPLVM,
 VLMM dynamics, latent-space particle filter) and streams the pose over CAN and UDP/OSC.
 Runs as the systemd service pirouette.service.")
set(CPACK_PACKAGE_FILE_NAME pirouette_${PROJECT_VERSION}_${_arch})
set(CPACK_DEB_COMPONENT_INSTALL OFF)
set(CPACK_COMPONENTS_ALL box)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${_arch})
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "passwd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd, udev, can-utils")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${_pkg}/postinst ${_pkg}/prerm ${_pkg}/postrm ${_pkg}/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_DIRECTORY ${CMAKE_BINARY_DIR}/package)
include(CPack)
