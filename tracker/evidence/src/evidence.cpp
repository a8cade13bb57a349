// SPDX-License-Identifier: Apache-2.0
#include "pirouette/evidence/evidence.h"

#include <algorithm>
#include <cmath>

#include "pirouette/common/log.h"

namespace pirouette::evidence {

void floorShadowRegion(const common::CameraCalibration &cam, const common::CaptureVolume &volume, float marginMm,
		       uint8_t *floor)
{
	const Eigen::Vector3d c = cam.centreWorld();
	const double y0 = volume.minMm.y();
	const double m = marginMm;
	for (int v = 0; v < cam.imageHeight; v++) {
		for (int u = 0; u < cam.imageWidth; u++) {
			const Eigen::Vector3d d = cam.pixelRayWorld(Eigen::Vector2d(u, v));
			bool on = false;
			if (std::abs(d.y()) > 1e-9) {
				const double s = (y0 - c.y()) / d.y();
				if (s > 0) {
					const Eigen::Vector3d p = c + s * d;
					on = p.x() >= volume.minMm.x() - m && p.x() <= volume.maxMm.x() + m &&
					     p.z() >= volume.minMm.z() - m && p.z() <= volume.maxMm.z() + m;
				}
			}
			floor[size_t(v) * size_t(cam.imageWidth) + size_t(u)] = on ? 1 : 0;
		}
	}
}

Status EvidenceStage::init(const common::Rig &rig, int blobCount, const EvidenceConfig &config)
{
	if (blobCount < 1 || blobCount > kMaxBlobs)
		return Status::error(-E2BIG, "evidence: blob count outside [1, kMaxBlobs]");
	config_ = config;
	blobCount_ = blobCount;
	cameraCount_ = rig.cameraCount();
	Status st = carver_.init(rig, config.voxels);
	if (!st)
		return st;
	for (int c = 0; c < cameraCount_; c++) {
		const common::CameraCalibration &cal = rig.cameras[size_t(c)];
		st = background_[c].init(cal.imageWidth, cal.imageHeight, config.silhouette);
		if (!st)
			return st;
		masks_[c].assign(size_t(cal.imageWidth) * size_t(cal.imageHeight), 0);
		if (config.silhouette.shadowMarginMm >= 0.f) {
			// The mask buffer holds the floor region until the first mask.
			floorShadowRegion(cal, rig.volume, config.silhouette.shadowMarginMm, masks_[c].data());
			background_[c].setShadowRegion(masks_[c].data());
			std::fill(masks_[c].begin(), masks_[c].end(), uint8_t(0));
		}
	}
	carver_.initOutput(voxels_);
	return fitter_.init(voxels_.fit.capacity, config.fit);
}

Status EvidenceStage::step(std::span<const ImageView> images, std::span<const BlobMixture> candidates,
			   EvidenceOutput &out)
{
	out.missingCameras = 0;
	out.failedCameras = 0;
	out.camerasUsed = 0;
	out.voxels = 0;
	out.fitPoints = 0;
	out.fit.lost = true;
	const uint8_t *use[kMaxCameras] = {};
	bool learning = false, anyReady = false;
	int learned = config_.silhouette.learnFrames;
	for (int c = 0; c < cameraCount_; c++) {
		out.foreground[c] = 0.f;
		const ImageView im = size_t(c) < images.size() ? images[size_t(c)] : ImageView{};
		BackgroundModel &bg = background_[c];
		// The frame that completes learning gives no mask yet.
		const bool wasLearning = bg.state() == SilhouetteState::Learning;
		const int fg = bg.step(im, masks_[c].data());
		if (fg < 0) {
			out.missingCameras |= 1u << c;
			continue;
		}
		if (wasLearning) {
			// Learning holds the stage only while no camera is ready: a
			// camera that came late (missing at start, reconnected) learns
			// its background alone and is left out until it is done.
			learning = true;
			learned = std::min(learned, bg.learnedFrames());
			continue;
		}
		anyReady = true;
		const float share = float(fg) / float(bg.width() * bg.height());
		out.foreground[c] = share;
		if (share > config_.silhouette.maxForeground) {
			out.failedCameras |= 1u << c; // exposure jump, covered lens...
			continue;
		}
		use[c] = masks_[c].data();
		out.camerasUsed++;
	}
	out.learnedFrames = learned;
	if (learning && !anyReady) {
		out.state = EvidenceState::Learning;
		return Status::ok();
	}
	Status st = carver_.step({ use, size_t(cameraCount_) }, images, voxels_);
	out.voxels = voxels_.count;
	out.fitPoints = voxels_.fit.count;
	if (st.code() == -ENODATA) {
		out.state = EvidenceState::NoData;
		return Status::ok();
	}
	if (!st)
		PLOG(Tracker, Warn, "evidence: %s (%d cells dropped)", st.message(), voxels_.overflow);
	return fitCandidates(candidates, out);
}

Status EvidenceStage::refit(std::span<const BlobMixture> candidates, EvidenceOutput &out)
{
	if (out.state == EvidenceState::Learning || out.state == EvidenceState::NoData)
		return Status::error(-ENODATA, "evidence: refit without voxels from step()");
	return fitCandidates(candidates, out);
}

Status EvidenceStage::fitCandidates(std::span<const BlobMixture> candidates, EvidenceOutput &out)
{
	if (candidates.empty()) {
		out.state = EvidenceState::Lost;
		return Status::ok();
	}
	Status st = fitter_.fit(voxels_.fit, candidates, out.fit);
	if (!st)
		return st;
	out.state = out.fit.lost ? EvidenceState::Lost : EvidenceState::Tracking;
	PLOG(Tracker, Debug,
	     "evidence: %s quality %.3f (explained %.3f x shape %.3f), volume %.0f, %d voxels, %d fit points, %d/%d blobs supported, candidate %d of %zu",
	     out.fit.lost ? "lost" : "tracking", out.fit.quality, out.fit.explained, out.fit.shape, out.fit.volume,
	     out.voxels, out.fitPoints, out.fit.supportedBlobs, out.fit.mixture.count, out.fit.candidate,
	     candidates.size());
	return Status::ok();
}

} // namespace pirouette::evidence
