// SPDX-License-Identifier: Apache-2.0
#include <cstdio>

#include "pirouette/common/log.h"

#include "manager_impl.h"

namespace pirouette::libcam {

Manager::Manager() : impl_(std::make_unique<Impl>()) {}

Manager::~Manager() { stop(); }

Status Manager::start()
{
	if (impl_->started)
		return Status::ok();
	impl_->cm = std::make_unique<::libcamera::CameraManager>();
	int r = impl_->cm->start();
	if (r < 0) {
		PLOG(Camera, Error, "libcamera: CameraManager::start() failed (%d)", r);
		impl_->cm.reset();
		return Status::error(r, "libcamera: camera manager failed to start");
	}
	impl_->started = true;
	PLOG(Camera, Info, "libcamera: %u camera(s) found", cameraCount());
	return Status::ok();
}

void Manager::stop()
{
	if (impl_->started)
		impl_->cm->stop();
	impl_->started = false;
	impl_->cm.reset();
}

bool Manager::started() const { return impl_->started; }

uint32_t Manager::cameraCount() const
{
	return impl_->started ? static_cast<uint32_t>(impl_->cm->cameras().size()) : 0;
}

bool Manager::cameraId(uint32_t i, char *buf, size_t size) const
{
	if (!impl_->started)
		return false;
	auto cams = impl_->cm->cameras();
	if (i >= cams.size())
		return false;
	std::snprintf(buf, size, "%s", cams[i]->id().c_str());
	return true;
}

} // namespace pirouette::libcam
