// SPDX-License-Identifier: Apache-2.0
#pragma once

// Replay of a recording (docs/recording-format.md) through the HAL: a
// Trigger that emits the recorded edges and Cameras that deliver the recorded
// PNGs with their recorded trigger sequence, timestamps and flags. Timing is
// either as recorded (the session sleeps on the given Clock until each
// recorded time, mapped so the first edge is at start()) or as fast as
// possible (no sleeping; timestamps still the recorded ones, shifted the same
// way). PNGs are decoded with libspng (image_file.h) into buffers allocated
// at configure(): after that a frame is read, decoded and delivered without
// allocating (host, aarch64 and armhf builds alike).

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pirouette/common/rig.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/trigger.h"
#include "pirouette/hal/virtual_camera.h"
#include "pirouette/hal/virtual_clock.h"
#include "pirouette/hal/virtual_trigger.h"
#include "pirouette/replay/image_file.h"

namespace pirouette::replay {

inline constexpr int kMaxCameras = common::Rig::kMaxCameras;

struct RecordingRow {
	uint64_t frame = 0;
	uint64_t triggerSeq = 0;
	int64_t triggerNs = 0;
	bool background = false;
	std::array<int64_t, kMaxCameras> camNs{};
	std::array<uint8_t, kMaxCameras> dropped{};
	std::array<uint32_t, kMaxCameras> flags{};
};

struct GroundTruthFrame {
	uint64_t frame = 0;
	std::array<std::array<double, 3>, 15> jointsMm{}; // body::kEvalJointNames order
	std::array<bool, 15> present{};
};

class Recording
{
public:
	// Reads rig.yaml and frames.csv (and checks their consistency). The
	// message names the file, line and field on failure.
	Status open(const std::string &dir, std::string *error = nullptr);
	const std::string &dir() const { return dir_; }
	const common::Rig &rig() const { return rig_; }
	const std::vector<RecordingRow> &rows() const { return rows_; }
	int cameraCount() const { return rig_.cameraCount(); }
	int backgroundFrames() const;
	std::string imagePath(int camera, uint64_t frame) const;
	// The same into buf (no allocation); false if it does not fit.
	bool imagePath(int camera, uint64_t frame, char *buf, size_t size) const;
	std::string maskPath(int camera, uint64_t frame) const;
	// Reads groundtruth.csv; `jointNames` gives the column order (15 names).
	Status loadGroundTruth(const std::array<const char *, 15> &jointNames, std::vector<GroundTruthFrame> &out,
			       std::string *error = nullptr) const;

private:
	std::string dir_;
	common::Rig rig_;
	std::vector<RecordingRow> rows_;
};

enum class Timing : uint8_t {
	Recorded, // sleep on the Clock until each recorded time
	AsFastAsPossible,
};

class ReplaySession;

// The recorded edges, in order (any TriggerConfig is accepted: the recording
// fixes the rate); waitEdge() gives -ENODATA at the end of the recording.
class ReplayTrigger : public hal::VirtualTrigger
{
private:
	friend class ReplaySession;
	void onStart() override;
	Status nextEdge(hal::TriggerEdge &out, int64_t timeoutNs) override;
	ReplaySession *session_ = nullptr;
	size_t cursor_ = 0;
};

class ReplayCamera : public hal::VirtualCamera
{
public:
	ReplayCamera() : VirtualCamera(hal::CameraState::Opened) {}
	Status configure(const hal::CameraConfig &config) override;
	// Next recorded frame of this camera (rows where it dropped are skipped,
	// the next frame then carries kFrameGapBefore). -ENODATA at the end,
	// -EIO when the PNG is missing, not a regular file, has the wrong size
	// or does not decode (replay::PngReader; the reason is logged).
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override;

	// Recording row of the last dequeued frame.
	size_t lastRow() const { return lastRow_; }
	// Images delivered / refused (-EIO) so far.
	uint64_t goodImages() const { return goodImages_; }
	uint64_t badImages() const { return badImages_; }
	// Why the first refused image was refused ("" if none was).
	const std::string &firstError() const { return firstError_; }

private:
	friend class ReplaySession;
	hal::CameraState onStart() override;
	ReplaySession *session_ = nullptr;
	PngReader png_;
	std::vector<uint8_t> decoded_; // width x height x 3: the decoder's output
	std::vector<char> path_;       // the image path, built per frame
	size_t cursor_ = 0;
	size_t lastRow_ = 0;
	uint64_t sequence_ = 0;
	uint64_t goodImages_ = 0, badImages_ = 0;
	std::string firstError_;
	bool gap_ = false;
};

class ReplaySession
{
public:
	ReplaySession(const Recording &recording, hal::Clock &clock, Timing timing);
	ReplayTrigger &trigger() { return trigger_; }
	ReplayCamera &camera(int i) { return *cameras_[static_cast<size_t>(i)]; }
	int cameraCount() const { return static_cast<int>(cameras_.size()); }
	const Recording &recording() const { return rec_; }
	// Recorded time -> Clock time (origin fixed at the first start()).
	int64_t mapNs(int64_t recordedNs) const { return recordedNs - rec0_ + origin_; }

private:
	friend class ReplayTrigger;
	friend class ReplayCamera;
	void ensureOrigin();
	// Waits until `t` (Recorded timing) if t <= now + timeout; false on timeout.
	bool waitUntil(int64_t t, int64_t timeoutNs);

	const Recording &rec_;
	hal::Clock &clock_;
	Timing timing_;
	ReplayTrigger trigger_;
	std::vector<std::unique_ptr<ReplayCamera>> cameras_;
	bool haveOrigin_ = false;
	int64_t origin_ = 0, rec0_ = 0;
};

// CLOCK_MONOTONIC as a hal::Clock, for replay at recorded speed (hal::VirtualClock
// for recorded timing in virtual time).
using MonotonicClock = hal::MonotonicClock;

} // namespace pirouette::replay
