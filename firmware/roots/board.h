// SPDX-License-Identifier: Apache-2.0
#pragma once

// What the board composition roots share: a root (board_sim.cpp,
// board_linux.cpp) builds and starts its backends and hands them over as a
// BoardIo; runFirmware() does the rest, the same for every board: outputs
// from the config (SocketCAN or candump, UDP/OSC), the model image (one file
// or A/B slots, signature when a key is configured), the tracking pipeline,
// the frame loop, and the end-of-run report.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pirouette/common/rig.h"
#include "pirouette/hal/status.h"

#include "config.h"
#include "loop.h"

namespace pirouette::v4l2 {
class V4l2Io;
}
namespace pirouette::gpiod {
class GpioLine;
}
namespace pirouette::socketcan {
class CanIo;
}

namespace pirouette::firmware {

struct RunOptions {
	std::string recordingDir; // sim board: the recording to replay (else live from sim.clip)
	std::string modelPath;    // overrides tracker.model of the config
	// Stop after this many processed frame sets (0 = until the end / a
	// signal), or once the trigger is lost and this many trigger periods of
	// rig time have passed.
	uint64_t frames = 0;
	const std::atomic<bool> *stop = nullptr; // set from a signal handler
	// Called with every 1 Hz health record, on the run's (non-realtime)
	// thread; tests watch the status with it.
	std::function<void(const hal::StatusRecord &)> onStatus;
	// Set from a signal handler (SIGUSR1): learn the background again.
	std::atomic<bool> *relearn = nullptr;
	// One more pose sink beside the config's (benches and tests watch every
	// pose with it; not owned).
	hal::PoseSink *observer = nullptr;
	// Paced output (`--realtime`): boards on a virtual clock (sim, replay)
	// hold each pose until the real time of its trigger edge (firmware::Pacer),
	// so the outputs run at the rig's frame rate instead of compute speed.
	// Boards on CLOCK_MONOTONIC (linux) are paced by their trigger already.
	bool paced = false;
};

class RetryingCamera;

// The backends of one board, built, configured and started by its root.
struct BoardIo {
	hal::Trigger *trigger = nullptr;
	std::array<hal::Camera *, kMaxCameras> cameras{};
	int cameraCount = 0;
	std::array<std::string, kMaxCameras> cameraNames{}; // rig name -> device, for the report
	hal::Clock *clock = nullptr;                        // rig time base (virtual in the simulator)
	hal::Clock *perfClock = nullptr;                    // CLOCK_MONOTONIC: stage timings
	uint64_t streamFrames = 0; // a finite live source's length (frame sets), 0 = until stopped
	// The backends are on CLOCK_MONOTONIC and may be used from the runner's
	// threads: run with LoopRunner (else one frame at a time, deterministic).
	bool threaded = false;
	LoopConfig loop{}; // frameBudgetNs is set from tracker.deadline_ms by runFirmware()
	// Devices reconnected in the background (linux board): cameras[i] is
	// retrying[i] when set; the CAN interface is then also opened even when
	// absent and reopened by the retrier.
	std::array<RetryingCamera *, kMaxCameras> retrying{};
	bool retryDevices = false;
	std::function<hal::DeviceState()> triggerState; // the trigger line, read at 1 Hz (null: always ok)
	socketcan::CanIo *canIo = nullptr;              // the SocketCAN seam (null: the system's; tests: a fake)
};

class BoardRoot
{
public:
	virtual ~BoardRoot() = default;
	virtual const char *name() const = 0;
	// Builds the backends; error names the device / file that failed.
	virtual Status build(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
			     std::string *error) = 0;
};

std::unique_ptr<BoardRoot> makeLinuxBoard();
// The same board on other system-call seams (the tests' fake V4L2 device and
// GPIO line); both must outlive the board.
std::unique_ptr<BoardRoot> makeLinuxBoard(v4l2::V4l2Io &v4l2, gpiod::GpioLine &gpio);
// The same with a GPIO trigger re-request interval (tests: shorter than 1 s).
std::unique_ptr<BoardRoot> makeLinuxBoard(v4l2::V4l2Io &v4l2, gpiod::GpioLine &gpio, int64_t gpioReopenNs);
std::unique_ptr<BoardRoot> makeSimBoard(); // host builds only (nullptr in cross builds)
// A recording replayed at its recorded timing on a virtual clock (every
// build; needs RunOptions::recordingDir). nullptr without hal_replay.
std::unique_ptr<BoardRoot> makeReplayBoard();

struct StageSummary {
	const char *name = "";
	uint64_t count = 0;                        // samples over the whole run
	double medianMs = 0, p99Ms = 0, maxMs = 0; // median, p99: the latest LoopConfig::samples; max: the run
};

struct SinkSummary {
	std::string name; // "candump /tmp/x.log", "osc 127.0.0.1:9000", ...
	uint64_t published = 0;
	uint64_t errors = 0;  // publish() failures
	uint64_t dropped = 0; // dropped inside the sink (full queue / socket buffer)
};

struct RunReport {
	std::string board, model, modelSlot, tracker;
	char slotLetter = 'F';       // the model's slot: 'A', 'B', or 'F' for a single file
	uint8_t modelState = 0;      // hal::StatusRecord::modelState: 0 ok, 1 trial, 2 fallback (at the end of the run)
	bool trialConfirmed = false; // this run confirmed the slot's trial
	std::vector<std::string> modelNotes; // slots refused or rejected at start, and why
	bool signatureChecked = false;
	int particles = 0;
	bool threaded = false;                                        // LoopRunner (else synchronous)
	uint64_t frames = 0;                                          // frame sets processed
	uint64_t sets = 0;                                            // frame sets acquired
	uint64_t droppedSets = 0, skippedSlots = 0, edgeOverruns = 0; // see LoopCounters, RunnerCounters
	double triggerRateHz = 0;                                     // threaded: measured from the edges' timestamps
	uint64_t poses = 0;                                           // poses handed to the sinks
	uint64_t trackedPoses = 0;
	uint64_t edgeTimeouts = 0, partialSets = 0, processErrors = 0;
	uint64_t triggerErrors = 0, triggerOutages = 0; // see LoopCounters
	double longestOutageS = 0;
	uint64_t droppedFrames = 0;  // camera frames missing from sets (frame-set assembler)
	uint64_t deadlineMisses = 0; // processing over tracker.deadline_ms (LoopConfig::frameBudgetNs)
	double deadlineMs = 0;
	uint64_t lostFrames = 0, reinitialisations = 0, reacquisitions = 0, headingFlips = 0;
	std::vector<SinkSummary> sinks;
	std::vector<StageSummary> stages;   // one per Series: acquire .. publish, frame, then the latencies
	std::vector<std::string> cameras;   // "name=device"
	std::vector<RealtimeStep> realtime; // threaded runs with realtime.enabled: each step, ok or a warning
	uint64_t statusRecords = 0;         // 1 Hz health records sent (STATUS=, MQTT, CAN PIR_STATUS, OSC)
	uint64_t cameraLosses = 0, cameraReconnects = 0; // devices gone mid-run / back (RetryingCamera)
	uint64_t backgroundRelearns = 0;
	bool paced = false; // RunOptions::paced on a virtual-clock board
	PacerStats pacer{};
	double wallSeconds = 0;
};

// Runs the loop on a built board until the end of the stream, opts.frames or
// opts.stop. false + error on a setup failure.
bool runFirmware(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io,
		 RunReport &report, std::string *error);

std::string formatReport(const RunReport &r);

} // namespace pirouette::firmware
