// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <memory>

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>

#include "pirouette/libcam/camera.h"

namespace pirouette::libcam {

struct Manager::Impl {
	std::unique_ptr<::libcamera::CameraManager> cm;
	bool started = false;
};

} // namespace pirouette::libcam
