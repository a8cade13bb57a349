// SPDX-License-Identifier: Apache-2.0
// Firmware config: the shipped configs load, save and load back equal; bad
// values are refused with the file, the field and what was expected.
#include "config.h"

#include <unistd.h>

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "dbc_reader.h"

using namespace pirouette;
using namespace pirouette::firmware;

namespace {

std::string tmpPath(const char *name)
{
	return testing::TempDir() + "/fwcfg_" + name + "_" + std::to_string(::getpid()) + ".yaml";
}

std::string src(const char *rel) { return std::string(PIROUETTE_SOURCE_DIR) + "/" + rel; }

// Loads `yaml` from a temp file; returns the error ("" when it loaded).
std::string loadText(const std::string &yaml, FirmwareConfig *out = nullptr)
{
	const std::string p = tmpPath("t");
	{
		std::ofstream f(p);
		f << "%YAML:1.0\n---\n" << yaml;
	}
	FirmwareConfig c;
	std::string err;
	const bool ok = bool(loadFirmwareConfig(p, c, &err));
	::unlink(p.c_str());
	if (out)
		*out = c;
	return ok ? std::string() : err;
}

} // namespace

TEST(FirmwareConfig, ShippedConfigsRoundTrip)
{
	for (const char *rel :
	     { "config/firmware/sim.yaml", "config/firmware/linux-example.yaml", "packaging/firmware.yaml" }) {
		FirmwareConfig a, b;
		std::string err;
		ASSERT_TRUE(loadFirmwareConfig(src(rel), a, &err)) << err;
		const std::string p = tmpPath("rt");
		ASSERT_TRUE(saveFirmwareConfig(p, a, &err)) << err;
		ASSERT_TRUE(loadFirmwareConfig(p, b, &err)) << err;
		EXPECT_TRUE(a == b) << rel;
		::unlink(p.c_str());
	}
}

// The installed config asks for real time within what the unit grants:
// SCHED_FIFO priorities up to LimitRTPRIO, locked memory with
// LimitMEMLOCK=infinity.
TEST(FirmwareConfig, PackagedConfigRealtimeFitsTheUnitsLimits)
{
	FirmwareConfig c;
	std::string err;
	ASSERT_TRUE(loadFirmwareConfig(src("packaging/firmware.yaml"), c, &err)) << err;
	std::ifstream unit(src("packaging/pirouette.service"));
	ASSERT_TRUE(unit.good());
	int rtprio = -1;
	bool memlock = false;
	for (std::string line; std::getline(unit, line);) {
		if (line.rfind("LimitRTPRIO=", 0) == 0)
			rtprio = std::stoi(line.substr(12));
		memlock = memlock || line == "LimitMEMLOCK=infinity";
	}
	EXPECT_TRUE(c.realtime.enabled) << "the unit's real-time limits are for the config's real-time threads";
	ASSERT_GT(rtprio, 0);
	for (const firmware::ThreadRealtime *t : { &c.realtime.trigger, &c.realtime.acquire, &c.realtime.process })
		EXPECT_LE(t->priority, rtprio) << "a SCHED_FIFO priority above the unit's LimitRTPRIO is refused";
	EXPECT_TRUE(!c.realtime.lockMemory || memlock) << "mlockall needs LimitMEMLOCK=infinity";
}

// One CAN story: every shipped firmware config uses the DBC's bitrate, and
// its trigger rate is the DBC's cycle time (within the 1 ms the attribute
// can express).
TEST(FirmwareConfig, ShippedConfigsAgreeWithTheDbc)
{
	const auto dbc = socketcan::test::Dbc::load(src("config/can/pirouette.dbc"));
	ASSERT_TRUE(dbc.attributes().count("Baudrate"));
	const unsigned long baud = std::stoul(dbc.attributes().at("Baudrate"));
	for (const char *rel :
	     { "config/firmware/sim.yaml", "config/firmware/linux-example.yaml", "packaging/firmware.yaml" }) {
		FirmwareConfig c;
		std::string err;
		ASSERT_TRUE(loadFirmwareConfig(src(rel), c, &err)) << err;
		EXPECT_EQ(c.can.bitrate, baud) << rel << ": can.bitrate differs from the DBC's Baudrate";
		const double periodMs = 1000.0 * c.trigger.rateDen / c.trigger.rateNum;
		for (auto &[id, m] : dbc.messages()) {
			if (m.name != "PIR_STATUS") { // the health frame: 1 Hz, not the pose rate
				EXPECT_NEAR(std::stod(m.attributes.at("GenMsgCycleTime")), periodMs, 1.0)
					<< rel << " " << m.name;
			}
		}
	}
	EXPECT_EQ(FirmwareConfig{}.can.bitrate, baud) << "the built-in default";
}

TEST(FirmwareConfig, ShippedValues)
{
	FirmwareConfig s, l;
	std::string err;
	ASSERT_TRUE(loadFirmwareConfig(src("config/firmware/sim.yaml"), s, &err)) << err;
	EXPECT_EQ(s.board, Board::Sim);
	EXPECT_TRUE(s.can.enabled);
	EXPECT_EQ(s.can.mode, CanOutput::Mode::Candump);
	EXPECT_TRUE(s.osc.enabled);
	EXPECT_EQ(s.osc.host, "127.0.0.1");
	EXPECT_EQ(s.osc.port, 9000);
	EXPECT_EQ(s.rig, "config/rigs/sim4.yaml");
	EXPECT_EQ(s.sim.clip, "tests/data/mocap/16_15_mb_120.bvh");
	EXPECT_EQ(s.sim.backgroundFrames, 30);
	ASSERT_TRUE(loadFirmwareConfig(src("config/firmware/linux-example.yaml"), l, &err)) << err;
	EXPECT_EQ(l.board, Board::Linux);
	EXPECT_EQ(l.cameras.size(), 4u);
	EXPECT_EQ(l.cameras[0].name, "office0");
	EXPECT_EQ(l.can.mode, CanOutput::Mode::SocketCan);
	EXPECT_EQ(l.trigger.gpioLine, 17u);
	EXPECT_EQ(l.tracker.slotA, "/var/lib/pirouette/model.a");
	EXPECT_EQ(l.tracker.particles, 500);
}

TEST(FirmwareConfig, DefaultsWhenSectionsAreMissing)
{
	FirmwareConfig c;
	EXPECT_EQ(loadText("board: sim\n", &c), "");
	EXPECT_FALSE(c.can.enabled);
	EXPECT_FALSE(c.osc.enabled);
	EXPECT_EQ(c.trigger.rateNum, 30u);
	EXPECT_FALSE(c.realtime.enabled);
}

TEST(FirmwareConfig, RealtimeSectionIsReadAndSaved)
{
	FirmwareConfig c;
	ASSERT_EQ(loadText("realtime: { enabled: 1, lock_memory: 0, prefault_stack_kib: 128, trigger_priority: 90,\n"
			   "            process_priority: 50, trigger_cpu: 2, process_cpu: 3 }\n",
			   &c),
		  "");
	EXPECT_TRUE(c.realtime.enabled);
	EXPECT_FALSE(c.realtime.lockMemory);
	EXPECT_EQ(c.realtime.prefaultStackBytes, 128u * 1024);
	EXPECT_EQ(c.realtime.trigger.priority, 90);
	EXPECT_EQ(c.realtime.acquire.priority, 70); // default
	EXPECT_EQ(c.realtime.process.priority, 50);
	EXPECT_EQ(c.realtime.trigger.cpu, 2);
	EXPECT_EQ(c.realtime.acquire.cpu, -1);
	EXPECT_EQ(c.realtime.process.cpu, 3);
	const std::string p = tmpPath("rt");
	std::string err;
	ASSERT_TRUE(saveFirmwareConfig(p, c, &err)) << err;
	FirmwareConfig back;
	ASSERT_TRUE(loadFirmwareConfig(p, back, &err)) << err;
	::unlink(p.c_str());
	EXPECT_TRUE(back == c);
	back.realtime.process.cpu = 1;
	EXPECT_FALSE(back == c);
}

TEST(FirmwareConfig, DevicesTrialAndRelearnAreReadAndSaved)
{
	FirmwareConfig c;
	ASSERT_EQ(loadText("devices: { retry_initial_ms: 250, retry_max_ms: 4000 }\n"
			   "tracker: { model: \"m.pmdl\", trial_frames: 90, relearn_empty_s: 60 }\n",
			   &c),
		  "");
	EXPECT_EQ(c.devices.retryInitialMs, 250u);
	EXPECT_EQ(c.devices.retryMaxMs, 4000u);
	EXPECT_EQ(c.tracker.trialFrames, 90u);
	EXPECT_EQ(c.tracker.relearnEmptyS, 60.0);
	const std::string p = tmpPath("dev");
	std::string err;
	ASSERT_TRUE(saveFirmwareConfig(p, c, &err)) << err;
	FirmwareConfig back;
	ASSERT_TRUE(loadFirmwareConfig(p, back, &err)) << err;
	::unlink(p.c_str());
	EXPECT_TRUE(back == c);
	back.devices.retryMaxMs = 5000;
	EXPECT_FALSE(back == c);
	FirmwareConfig d;
	ASSERT_EQ(loadText("board: sim\n", &d), "");
	EXPECT_EQ(d.devices.retryInitialMs, 500u) << "defaults";
	EXPECT_EQ(d.tracker.trialFrames, 300u);
	EXPECT_EQ(d.tracker.relearnEmptyS, 0.0);
}

TEST(FirmwareConfig, ErrorsNameFileFieldAndExpectation)
{
	struct Case {
		const char *yaml, *field, *expected;
	};
	const Case cases[] = {
		{ "board: box\n", "board", "expected one of sim, linux" },
		{ "trigger: { mode: sometimes }\n", "trigger.mode", "expected one of output, external" },
		{ "trigger: { rate_num: 0 }\n", "trigger.rate_num", "expected an integer in [1" },
		{ "trigger: { pulse_width_us: 40000 }\n", "trigger.pulse_width_us", "shorter than the trigger period" },
		{ "trigger: { gpio_line: \"x\" }\n", "trigger.gpio_line", "expected a number" },
		{ "outputs: { osc: { port: 70000 } }\n", "outputs.osc.port", "expected an integer in [1, 65535]" },
		{ "outputs: { osc: { host: \"bad host!\" } }\n", "outputs.osc.host",
		  "dotted IPv4 address or a host name" },
		{ "outputs: { osc: { host: \"-lead.example\" } }\n", "outputs.osc.host", "or a host name" },
		{ "outputs: { osc: { host: \"239.1.2.3\" } }\n", "outputs.osc.multicast", "expected 1" },
		{ "outputs: { can: { mode: candump } }\n", "outputs.can.log_path", "expected a file" },
		{ "outputs: { can: { mode: flexray } }\n", "outputs.can.mode", "expected one of socketcan, candump" },
		{ "tracker: { model: \"m\", slot_a: \"a\", slot_b: \"b\" }\n", "tracker.model", "not both" },
		{ "tracker: { slot_a: \"a\" }\n", "tracker.slot_b", "expected both" },
		{ "tracker: { deadline_ms: 0 }\n", "tracker.deadline_ms", "expected 0 < ms" },
		{ "board: linux\n", "cameras", "one device per rig camera" },
		{ "cameras:\n  - { name: \"c0\" }\n", "cameras[0].device", "expected a device path" },
		{ "cameras: 3\n", "cameras", "expected a sequence" },
		{ "trigger: { rate: 30 }\n", "trigger.rate", "unknown field (expected one of mode, rate_num" },
		{ "tracker: { publickey: \"k\" }\n", "tracker.publickey", "unknown field" },
		{ "camera: []\n", "camera", "unknown field (expected one of board, rig," },
		{ "sim: { clp: \"x.bvh\" }\n", "sim.clp", "unknown field (expected one of clip, amc," },
		{ "sim: { clip: \"x.c3d\" }\n", "sim.clip", "expected a .bvh file, an .asf file (with sim.amc)" },
		{ "sim: { clip: \"x.asf\" }\n", "sim.amc", "expected the .amc motion file" },
		{ "sim: { clip: \"x.bvh\", amc: \"x.amc\" }\n", "sim.amc", "only with an .asf clip" },
		{ "sim: { frames: -1 }\n", "sim.frames", "expected an integer in [0" },
		{ "sim: { shape: \"round\" }\n", "sim.shape", "expected one of default, slim" },
		{ "sim: 3\n", "sim", "expected a map" },
		{ "trigger: 3\n", "trigger", "expected a map" },
		{ "outputs: { mqtt: { box_id: \"a/b\" } }\n", "outputs.mqtt.box_id", "one MQTT topic level" },
		{ "outputs: { mqtt: { box_id: \"k1\", port: 0 } }\n", "outputs.mqtt.port",
		  "expected an integer in [1" },
		{ "outputs: { mqtt: { box_id: \"k1\", keepalive_s: 1 } }\n", "outputs.mqtt.keepalive_s", "[5, 600]" },
		{ "outputs: { mqtt: { box_id: \"k1\", qos: 2 } }\n", "outputs.mqtt.qos", "unknown field" },
		{ "realtime: { process_priority: 120 }\n", "realtime.process_priority",
		  "expected an integer in [0, 99]" },
		{ "realtime: { acquire_cpu: -2 }\n", "realtime.acquire_cpu", "expected an integer in [-1, 1023]" },
		{ "realtime: { mlock: 1 }\n", "realtime.mlock", "unknown field (expected one of enabled, lock_memory" },
		{ "devices: { retry_initial_ms: 5 }\n", "devices.retry_initial_ms", "expected an integer in [10" },
		{ "devices: { retry_initial_ms: 9000, retry_max_ms: 1000 }\n", "devices.retry_initial_ms",
		  "expected <= devices.retry_max_ms" },
		{ "devices: { retry: 1 }\n", "devices.retry", "unknown field (expected one of retry_initial_ms" },
		{ "tracker: { trial_frames: 0 }\n", "tracker.trial_frames", "expected an integer in [1" },
		{ "tracker: { relearn_empty_s: -1 }\n", "tracker.relearn_empty_s", "expected 0 (off)" },
	};
	for (const Case &c : cases) {
		const std::string err = loadText(c.yaml);
		EXPECT_NE(err.find("fwcfg_t_"), std::string::npos) << c.yaml << " -> " << err;
		EXPECT_NE(err.find(c.field), std::string::npos) << c.yaml << " -> " << err;
		EXPECT_NE(err.find(c.expected), std::string::npos) << c.yaml << " -> " << err;
	}
}

// Host names are accepted as written (the OSC sink resolves them when it
// opens; tests/hal/udp/osc_sink_test.cpp); the multicast check applies to
// numeric addresses.
TEST(FirmwareConfig, OscHostNames)
{
	for (const char *host : { "localhost", "stage-pc.local", "vmc-receiver", "10.0.0.7" }) {
		FirmwareConfig c;
		const std::string err =
			loadText(std::string("outputs: { osc: { enabled: 1, host: \"") + host + "\" } }\n", &c);
		EXPECT_EQ(err, "") << host;
		EXPECT_EQ(c.osc.host, host);
	}
}

TEST(FirmwareConfig, MissingFileIsNamed)
{
	FirmwareConfig c;
	std::string err;
	EXPECT_FALSE(loadFirmwareConfig("/nonexistent/fw.yaml", c, &err));
	EXPECT_NE(err.find("/nonexistent/fw.yaml"), std::string::npos) << err;
}
