# SPDX-License-Identifier: Apache-2.0
# hal_replay: a recording (docs/recording-format.md) played back behind the
# Camera and Trigger interfaces, PNGs decoded by libspng: host and cross
# builds (the replay board). hal_replay_writer: writing recordings
# (`pirouette sim render`), host only (OpenCV imgcodecs).
if(TARGET PkgConfig::SPNG)
  pirouette_component(NAME hal_replay
    SOURCES src/image_file.cpp src/recording.cpp src/replay.cpp
    PUBLIC_LIBS hal common
    PRIVATE_LIBS PkgConfig::SPNG)
endif()
if(TARGET hal_replay AND TARGET OpenCV::host)
  pirouette_component(NAME hal_replay_writer
    SOURCES src/writer.cpp
    PUBLIC_LIBS hal_replay OpenCV::host)
endif()
