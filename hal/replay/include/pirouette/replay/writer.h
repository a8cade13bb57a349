// SPDX-License-Identifier: Apache-2.0
#pragma once

// Writing a recording (docs/recording-format.md): RecordingWriter builds it
// in DIR.tmp-<pid> and renames it into place in finish(), so a reader never
// sees half a recording; capture() fills one from any Trigger + Cameras (the
// simulator or real hardware). Host-side (PNG via imgcodecs).

#include <cstdint>
#include <string>
#include <vector>

#include "pirouette/common/rig.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/trigger.h"

namespace pirouette::replay {

struct RecordingMeta {
	std::string generator;
	std::string clip;
	uint64_t seed = 0;
};

class RecordingWriter
{
public:
	~RecordingWriter(); // removes the temporary directory unless finish() succeeded

	// `overwrite`: replace an existing DIR (only after the new one is complete).
	Status begin(const std::string &dir, const common::Rig &rig, bool overwrite, std::string *error = nullptr);
	// One frames.csv row. frames[i] == nullptr: camera i dropped this frame.
	// masks (optional, per camera, width*height 0/255) go to mask<i>/.
	// Returns the row's frame index in `frameOut`.
	Status addFrame(uint64_t triggerSeq, int64_t triggerNs, bool background, const hal::FrameBuffer *const *frames,
			const uint8_t *const *masks, uint64_t &frameOut, std::string *error = nullptr);
	void addGroundTruth(uint64_t frame, const char *joint, const double xyzMm[3]);
	// Where extra files (groundtruth.bvh) go before finish().
	const std::string &tmpDir() const { return tmp_; }
	Status finish(const RecordingMeta &meta, std::string *error = nullptr);

	uint64_t frameCount() const { return frames_; }

private:
	std::string dir_, tmp_;
	int cameras_ = 0;
	bool overwrite_ = false, open_ = false;
	uint64_t frames_ = 0, background_ = 0;
	std::string framesCsv_, truthCsv_;
};

struct CaptureOptions {
	uint64_t slots = 0;           // stop after the edge with trigger_seq >= slots - 1 (0: run until no edge)
	uint64_t backgroundSlots = 0; // rows with trigger_seq < this are flagged background
	int64_t edgeTimeoutNs = 2'000'000'000;
	int64_t frameWaitNs = 100'000'000; // how long after an edge to wait for each camera's frame
	int64_t lateAfterNs = 50'000'000;  // frames dequeued later than this after the edge get kFrameLate
	int64_t pollNs = 1'000'000;        // poll period while frames of an edge are outstanding
};

// Called for every row written (ground truth, masks). Return false to abort.
class CaptureHook
{
public:
	virtual ~CaptureHook() = default;
	// Called before the row is written: may fill masks[i] (nullptr = none).
	virtual void masksFor(const hal::FrameBuffer *const *frames, int cameras, const uint8_t **masks)
	{
		(void)frames;
		(void)cameras;
		(void)masks;
	}
	virtual bool onRow(uint64_t frame, uint64_t triggerSeq, bool background, RecordingWriter &writer) = 0;
};

struct CaptureStats {
	uint64_t rows = 0;
	std::vector<uint64_t> dropped, late, errors; // per camera
};

// Reads edges from `trigger` and one frame per camera per edge (matched by
// trigger sequence; stale frames are released, early ones held for their
// edge; cameras are polled every pollNs so each frame's dequeue time is
// within pollNs of its arrival) and writes them. A camera that delivers
// nothing by frameWaitNs after the edge, or reports -ENODEV, is recorded as
// dropped for that edge. Trigger and cameras must be started.
Status capture(hal::Trigger &trigger, hal::Camera *const *cameras, int n, hal::Clock &clock,
	       const CaptureOptions &options, RecordingWriter &writer, CaptureHook *hook, CaptureStats &stats,
	       std::string *error = nullptr);

} // namespace pirouette::replay
