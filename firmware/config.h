// SPDX-License-Identifier: Apache-2.0
#pragma once

// Firmware configuration, split by concern (CONVENTIONS.md): the rig YAML
// (common/rig.h) holds cameras and calibration; this file holds the rest --
// trigger, camera devices (linux board), outputs, tracker -- parsed once at
// start-up into plain structs and validated. Errors name the file, the field
// and what was expected. Init-time code: std::string is fine here, nothing of
// this is touched on the hot path.

#include <cstdint>
#include <string>
#include <vector>

#include "pirouette/common/status.h"

#include "realtime.h"

namespace pirouette::firmware {

enum class Board : uint8_t { Sim, Linux };
const char *boardName(Board b);

struct TriggerSettings {
	enum class Mode : uint8_t { Output, External };
	Mode mode = Mode::Output;
	uint32_t rateNum = 30, rateDen = 1; // pulses per second as a fraction
	uint32_t pulseWidthUs = 1000;
	std::string gpioChip = "gpiochip0"; // name, /dev path, label or number
	uint32_t gpioLine = 0;
	bool activeHigh = true;
};

// One V4L2 device per rig camera, matched by the rig camera's name.
struct CameraDevice {
	std::string name;           // rig camera name
	std::string device;         // /dev/videoN, /dev/v4l/by-path/..., or a by-id name
	std::string triggerControl; // V4L2 control that enables external trigger ("" = none)
	int32_t triggerOn = 1, triggerOff = 0;
	uint32_t exposureUs = 0; // 0 = ask the driver
};

struct CanOutput {
	enum class Mode : uint8_t { SocketCan, Candump };
	bool enabled = false;
	Mode mode = Mode::Candump;
	std::string interface = "can0"; // SocketCAN interface (also the name in the candump log)
	std::string logPath;            // candump mode: the log file
	uint32_t bitrate =
		500000; // the DBC's Baudrate; the interface is brought up at it outside (`ip link`, docs/hardware.md)
};

struct OscOutput {
	enum class Schema : uint8_t { Pirouette, Vmc };
	bool enabled = false;
	std::string host = "127.0.0.1"; // IPv4, unicast or multicast
	uint16_t port = 9000;
	bool multicast = false; // must agree with host (224.0.0.0/4)
	uint8_t multicastTtl = 1;
	std::string multicastInterface;
	Schema schema = Schema::Pirouette;
};

// Fleet status: the 1 Hz health record as retained JSON on
// pirouette/<box_id>/status of an existing broker, last will "offline",
// commands on pirouette/<box_id>/cmd (hal/mqtt, docs/deployment.md).
struct MqttOutput {
	bool enabled = false;
	std::string host = "127.0.0.1"; // broker host name or address
	uint16_t port = 1883;
	std::string boxId;        // one topic level: [A-Za-z0-9_-]{1,32}
	std::string username;     // "" = anonymous
	std::string passwordFile; // file holding the password (kept out of the config)
	int keepaliveS = 10;
};

struct TrackerSettings {
	std::string model;        // one image, or
	std::string slotA, slotB; // A/B slots (newest valid wins)
	std::string publicKey;    // hex key file (pirouette model keygen); "" = unsigned accepted
	int particles = 0;        // 0 = the model's default
	uint64_t seed = 1;
	double deadlineMs = 33.3; // per-frame processing deadline, counted when missed
	// A/B slots: a slot installed on trial (`pirouette model install`) is
	// confirmed after this many processed frame sets without a processing
	// error; until then a failure to load or start it falls back to the
	// other slot (docs/model-image.md, "Trial and fallback").
	uint32_t trialFrames = 300;
	// Background re-learn when the scene has been empty (no subject found,
	// no occupied volume) for this long; 0 = only on command.
	double relearnEmptyS = 0;
};

// Devices missing at start or lost mid-run: reconnected in the background
// with a back-off from retry_initial_ms doubling up to retry_max_ms.
struct DeviceSettings {
	uint32_t retryInitialMs = 500;
	uint32_t retryMaxMs = 8000;
};

// Sim board, live mode (no --recording): the subject rendered on the fly from
// a mocap clip through hal_sim. Host builds only (the mocap readers).
struct SimSettings {
	std::string clip;              // a .bvh, an .asf (with amc), or "synthetic" (a walker)
	std::string amc;               // the motion of an .asf clip
	uint64_t frames = 0;           // motion frames (0 = the whole clip; synthetic: 10 s)
	int backgroundFrames = 30;     // empty-scene frames first (the evidence stage learns from them)
	std::string faults;            // sim config: noise, drift, faults (docs/simulator.md); "" = defaults
	std::string shape = "default"; // subject shape preset: default slim heavy tall short
};

struct FirmwareConfig {
	RealtimeSettings realtime; // linux board's LoopRunner threads
	Board board = Board::Sim;
	std::string rig; // the rig YAML (cameras, calibration); --rig overrides
	TriggerSettings trigger;
	std::vector<CameraDevice> cameras; // linux board only
	CanOutput can;
	OscOutput osc;
	MqttOutput mqtt;
	TrackerSettings tracker;
	SimSettings sim;
	DeviceSettings devices;
};

// Parses and validates `path`. Relative paths inside (model, log, key) stay
// as written (relative to the working directory).
Status loadFirmwareConfig(const std::string &path, FirmwareConfig &out, std::string *error);
// Checks a config in memory; `source` names it in messages.
Status validateFirmwareConfig(const FirmwareConfig &cfg, const std::string &source, std::string *error);
// Writes a config that loadFirmwareConfig reads back equal (tmp + rename).
Status saveFirmwareConfig(const std::string &path, const FirmwareConfig &cfg, std::string *error);

bool operator==(const FirmwareConfig &a, const FirmwareConfig &b);

} // namespace pirouette::firmware
