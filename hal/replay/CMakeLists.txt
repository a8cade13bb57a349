# SPDX-License-Identifier: Apache-2.0
# hal_replay: a recording (docs/recording-format.md) played back behind the
# Camera and Trigger interfaces. Host-only: PNG decoding needs imgcodecs.
if(TARGET OpenCV::host)
  pirouette_component(NAME hal_replay
    SOURCES src/image_file.cpp src/recording.cpp src/replay.cpp src/writer.cpp
    PUBLIC_LIBS hal common OpenCV::host)  # image_file.h hands out cv::Mat
endif()
