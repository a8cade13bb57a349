// SPDX-License-Identifier: Apache-2.0
#include "config.h"

#include <strings.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <opencv2/core.hpp>

#include "pirouette/common/config_reader.h"
#include "pirouette/common/cv_error.h"

namespace pirouette::firmware {

namespace {

using Reader = common::ConfigReader;

bool ipv4(const std::string &s, uint32_t &hostOrder)
{
	unsigned a, b, c, d;
	char tail;
	if (sscanf(s.c_str(), "%u.%u.%u.%u%c", &a, &b, &c, &d, &tail) != 4 || a > 255 || b > 255 || c > 255 || d > 255)
		return false;
	hostOrder = (a << 24) | (b << 16) | (c << 8) | d;
	return true;
}

// RFC 1123 host name syntax (letters, digits, '-', dots between labels);
// whether it resolves is checked when the OSC sink opens (getaddrinfo).
bool hostName(const std::string &s)
{
	if (s.empty() || s.size() > 253 || s.front() == '.' || s.back() == '-')
		return false;
	size_t label = 0;
	for (size_t i = 0; i < s.size(); ++i) {
		const char ch = s[i];
		if (ch == '.') {
			if (label == 0 || s[i - 1] == '-')
				return false;
			label = 0;
		} else if (std::isalnum(static_cast<unsigned char>(ch)) || (ch == '-' && label > 0)) {
			if (++label > 63)
				return false;
		} else
			return false;
	}
	return true;
}

Status bad(std::string *error, const std::string &msg)
{
	if (error)
		*error = msg;
	return Status::error(-EINVAL, "invalid firmware config");
}

} // namespace

const char *boardName(Board b) { return b == Board::Linux ? "linux" : "sim"; }

Status validateFirmwareConfig(const FirmwareConfig &c, const std::string &src, std::string *error)
{
	const TriggerSettings &t = c.trigger;
	if (t.rateNum == 0 || t.rateDen == 0)
		return bad(error, src + ": trigger.rate_num/rate_den: expected > 0");
	const double periodUs = 1e6 * double(t.rateDen) / double(t.rateNum);
	if (t.pulseWidthUs == 0 || double(t.pulseWidthUs) >= periodUs)
		return bad(error, src + ": trigger.pulse_width_us: expected > 0 and shorter than the trigger period (" +
					  std::to_string(int(periodUs)) + " us)");
	if (c.board == Board::Linux && t.gpioChip.empty())
		return bad(error, src + ": trigger.gpio_chip: expected a chip name for the linux board");
	for (size_t i = 0; i < c.cameras.size(); ++i) {
		const std::string f = src + ": cameras[" + std::to_string(i) + "]";
		if (c.cameras[i].name.empty())
			return bad(error, f + ".name: expected the rig camera name");
		if (c.cameras[i].device.empty())
			return bad(error, f + ".device: expected a device path");
		for (size_t j = 0; j < i; ++j)
			if (c.cameras[j].name == c.cameras[i].name)
				return bad(error, f + ".name: '" + c.cameras[i].name + "' listed twice");
	}
	if (c.board == Board::Linux && c.cameras.empty())
		return bad(error, src + ": cameras: expected one device per rig camera for the linux board");
	if (c.can.enabled) {
		if (c.can.interface.empty() || c.can.interface.size() >= 16)
			return bad(error, src + ": outputs.can.interface: expected 1..15 characters");
		if (c.can.mode == CanOutput::Mode::Candump && c.can.logPath.empty())
			return bad(error, src + ": outputs.can.log_path: expected a file for mode candump");
	}
	if (c.osc.enabled) {
		uint32_t a = 0;
		const bool numeric = ipv4(c.osc.host, a);
		if (!numeric && !hostName(c.osc.host))
			return bad(error,
				   src + ": outputs.osc.host: expected a dotted IPv4 address or a host name, got '" +
					   c.osc.host + "'");
		const bool mc = (a >> 28) == 0xE;
		if (numeric && mc != c.osc.multicast)
			return bad(error, src + ": outputs.osc.multicast: " +
						  (mc ? "host is a multicast address, expected 1"
						      : "host is not in 224.0.0.0/4, expected 0"));
		if (c.osc.port == 0)
			return bad(error, src + ": outputs.osc.port: expected 1..65535");
		if (!c.osc.multicastInterface.empty() && !ipv4(c.osc.multicastInterface, a))
			return bad(error, src + ": outputs.osc.multicast_interface: expected a dotted IPv4 address");
	}
	const TrackerSettings &k = c.tracker;
	if (!k.model.empty() && (!k.slotA.empty() || !k.slotB.empty()))
		return bad(error, src + ": tracker.model: expected either model or slot_a/slot_b, not both");
	if (k.slotA.empty() != k.slotB.empty())
		return bad(error, src + ": tracker.slot_b: expected both slot_a and slot_b");
	if (k.particles < 0)
		return bad(error, src + ": tracker.particles: expected >= 0");
	if (!(k.deadlineMs > 0.0) || k.deadlineMs > 10000.0)
		return bad(error, src + ": tracker.deadline_ms: expected 0 < ms <= 10000");
	if (!(k.relearnEmptyS >= 0.0) || k.relearnEmptyS > 86400.0)
		return bad(error, src + ": tracker.relearn_empty_s: expected 0 (off) <= s <= 86400");
	if (c.devices.retryInitialMs > c.devices.retryMaxMs)
		return bad(error, src + ": devices.retry_initial_ms: expected <= devices.retry_max_ms (" +
					  std::to_string(c.devices.retryMaxMs) + ")");
	const SimSettings &m = c.sim;
	auto endsWith = [](const std::string &p, const char *ext) {
		const size_t n = strlen(ext);
		return p.size() >= n && strcasecmp(p.c_str() + p.size() - n, ext) == 0;
	};
	if (!m.amc.empty() && !endsWith(m.clip, ".asf"))
		return bad(error, src + ": sim.amc: expected only with an .asf clip (sim.clip is '" + m.clip + "')");
	if (endsWith(m.clip, ".asf") && m.amc.empty())
		return bad(error, src + ": sim.amc: expected the .amc motion file of the .asf clip " + m.clip);
	if (!m.clip.empty() && m.clip != "synthetic" && !endsWith(m.clip, ".bvh") && !endsWith(m.clip, ".asf"))
		return bad(error,
			   src + ": sim.clip: expected a .bvh file, an .asf file (with sim.amc) or synthetic, got '" +
				   m.clip + "'");
	if (m.shape != "default" && m.shape != "slim" && m.shape != "heavy" && m.shape != "tall" && m.shape != "short")
		return bad(error, src + ": sim.shape: expected one of default, slim, heavy, tall, short, got '" +
					  m.shape + "'");
	return Status::ok();
}

Status loadFirmwareConfig(const std::string &path, FirmwareConfig &out, std::string *error)
{
	Reader r;
	if (!r.open(path, "firmware config"))
		return bad(error, r.error());
	// Outside input: a document that is not a map, or any other shape the
	// FileNode accessors throw on, ends as a message, never as an abort.
	try {
		if (!r.root().isMap())
			return bad(error, path + ": expected a YAML map of sections (board, rig, trigger, cameras, "
						 "outputs, tracker, sim, realtime, devices)");
		FirmwareConfig c;
		const cv::FileNode root = r.root();
		r.known(root, "",
			{ "board", "rig", "trigger", "cameras", "outputs", "tracker", "sim", "realtime", "devices" });
		c.board = Board(r.choice(root, "board", "", { "sim", "linux" }, int(c.board)));
		r.str(root, "rig", "", c.rig);

		const cv::FileNode t = r.section(root, "trigger");
		const std::string tp = "trigger.";
		r.known(t, tp,
			{ "mode", "rate_num", "rate_den", "pulse_width_us", "gpio_chip", "gpio_line", "active_high" });
		c.trigger.mode = TriggerSettings::Mode(r.choice(t, "mode", tp, { "output", "external" }, 0));
		r.integer(t, "rate_num", tp, c.trigger.rateNum, 1, 1000000);
		r.integer(t, "rate_den", tp, c.trigger.rateDen, 1, 1000000);
		r.integer(t, "pulse_width_us", tp, c.trigger.pulseWidthUs, 1, 1000000);
		r.str(t, "gpio_chip", tp, c.trigger.gpioChip);
		r.integer(t, "gpio_line", tp, c.trigger.gpioLine, 0, 4095);
		r.flag(t, "active_high", tp, c.trigger.activeHigh);

		const cv::FileNode cams = root["cameras"];
		if (!cams.empty() && !cams.isNone() && !cams.isSeq())
			r.fail("cameras", "expected a sequence of {name, device}");
		else if (cams.isSeq())
			for (int i = 0; i < int(cams.size()); ++i) {
				const cv::FileNode n = cams[i];
				const std::string cp = "cameras[" + std::to_string(i) + "].";
				if (!n.isMap()) {
					r.fail(cp.substr(0, cp.size() - 1), "expected a map {name, device}");
					break;
				}
				r.known(n, cp,
					{ "name", "device", "trigger_control", "trigger_on", "trigger_off",
					  "exposure_us" });
				CameraDevice d;
				r.str(n, "name", cp, d.name);
				r.str(n, "device", cp, d.device);
				r.str(n, "trigger_control", cp, d.triggerControl);
				r.integer(n, "trigger_on", cp, d.triggerOn, -2147483648.0, 2147483647.0);
				r.integer(n, "trigger_off", cp, d.triggerOff, -2147483648.0, 2147483647.0);
				r.integer(n, "exposure_us", cp, d.exposureUs, 0, 1000000);
				c.cameras.push_back(d);
			}

		const cv::FileNode o = r.section(root, "outputs");
		if (!o.empty() && o.isMap()) {
			r.known(o, "outputs.", { "can", "osc", "mqtt" });
			const cv::FileNode can = o["can"];
			const std::string kp = "outputs.can.";
			if (!can.empty() && can.isMap()) {
				r.known(can, kp, { "enabled", "mode", "interface", "log_path", "bitrate" });
				c.can.enabled = true;
				r.flag(can, "enabled", kp, c.can.enabled);
				c.can.mode = CanOutput::Mode(
					r.choice(can, "mode", kp, { "socketcan", "candump" }, int(c.can.mode)));
				r.str(can, "interface", kp, c.can.interface);
				r.str(can, "log_path", kp, c.can.logPath);
				r.integer(can, "bitrate", kp, c.can.bitrate, 10000, 8000000);
			} else if (!can.empty() && !can.isNone())
				r.fail("outputs.can", "expected a map");
			const cv::FileNode osc = o["osc"];
			const std::string op = "outputs.osc.";
			if (!osc.empty() && osc.isMap()) {
				r.known(osc, op,
					{ "enabled", "host", "port", "multicast", "multicast_ttl",
					  "multicast_interface", "schema" });
				c.osc.enabled = true;
				r.flag(osc, "enabled", op, c.osc.enabled);
				r.str(osc, "host", op, c.osc.host);
				r.integer(osc, "port", op, c.osc.port, 1, 65535);
				r.flag(osc, "multicast", op, c.osc.multicast);
				r.integer(osc, "multicast_ttl", op, c.osc.multicastTtl, 0, 255);
				r.str(osc, "multicast_interface", op, c.osc.multicastInterface);
				c.osc.schema =
					OscOutput::Schema(r.choice(osc, "schema", op, { "pirouette", "vmc" }, 0));
			} else if (!osc.empty() && !osc.isNone())
				r.fail("outputs.osc", "expected a map");
			const cv::FileNode mq = o["mqtt"];
			const std::string mp = "outputs.mqtt.";
			if (!mq.empty() && mq.isMap()) {
				r.known(mq, mp,
					{ "enabled", "host", "port", "box_id", "username", "password_file",
					  "keepalive_s" });
				c.mqtt.enabled = true;
				r.flag(mq, "enabled", mp, c.mqtt.enabled);
				r.str(mq, "host", mp, c.mqtt.host);
				r.integer(mq, "port", mp, c.mqtt.port, 1, 65535);
				r.str(mq, "box_id", mp, c.mqtt.boxId);
				r.str(mq, "username", mp, c.mqtt.username);
				r.str(mq, "password_file", mp, c.mqtt.passwordFile);
				r.integer(mq, "keepalive_s", mp, c.mqtt.keepaliveS, 5, 600);
				if (c.mqtt.enabled) {
					bool idOk = !c.mqtt.boxId.empty() && c.mqtt.boxId.size() <= 32;
					for (char ch : c.mqtt.boxId)
						idOk = idOk && ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
								(ch >= '0' && ch <= '9') || ch == '_' || ch == '-');
					if (!idOk)
						r.fail("outputs.mqtt.box_id",
						       "expected 1-32 characters of [A-Za-z0-9_-] (one MQTT topic level), got '" +
							       c.mqtt.boxId + "'");
					if (c.mqtt.host.empty())
						r.fail("outputs.mqtt.host",
						       "expected the broker's host name or address");
				}
			} else if (!mq.empty() && !mq.isNone())
				r.fail("outputs.mqtt", "expected a map");
		}

		const cv::FileNode k = r.section(root, "tracker");
		const std::string kp = "tracker.";
		r.known(k, kp,
			{ "model", "slot_a", "slot_b", "public_key", "particles", "seed", "deadline_ms", "trial_frames",
			  "relearn_empty_s" });
		r.str(k, "model", kp, c.tracker.model);
		r.str(k, "slot_a", kp, c.tracker.slotA);
		r.str(k, "slot_b", kp, c.tracker.slotB);
		r.str(k, "public_key", kp, c.tracker.publicKey);
		r.integer(k, "particles", kp, c.tracker.particles, 0, 100000);
		r.integer(k, "seed", kp, c.tracker.seed, 0, 9007199254740992.0);
		r.number(k, "deadline_ms", kp, c.tracker.deadlineMs);
		r.integer(k, "trial_frames", kp, c.tracker.trialFrames, 1, 1000000);
		r.number(k, "relearn_empty_s", kp, c.tracker.relearnEmptyS);

		const cv::FileNode sm = r.section(root, "sim");
		const std::string sp = "sim.";
		r.known(sm, sp, { "clip", "amc", "frames", "background_frames", "faults", "shape" });
		r.str(sm, "clip", sp, c.sim.clip);
		r.str(sm, "amc", sp, c.sim.amc);
		r.integer(sm, "frames", sp, c.sim.frames, 0, 1e7);
		r.integer(sm, "background_frames", sp, c.sim.backgroundFrames, 0, 100000);
		r.str(sm, "faults", sp, c.sim.faults);
		r.str(sm, "shape", sp, c.sim.shape);

		const cv::FileNode rt = r.section(root, "realtime");
		const std::string rp = "realtime.";
		r.known(rt, rp,
			{ "enabled", "lock_memory", "prefault_stack_kib", "trigger_priority", "acquire_priority",
			  "process_priority", "trigger_cpu", "acquire_cpu", "process_cpu" });
		RealtimeSettings &R = c.realtime;
		r.flag(rt, "enabled", rp, R.enabled);
		r.flag(rt, "lock_memory", rp, R.lockMemory);
		size_t kib = R.prefaultStackBytes / 1024;
		r.integer(rt, "prefault_stack_kib", rp, kib, 0, 65536);
		R.prefaultStackBytes = kib * 1024;
		r.integer(rt, "trigger_priority", rp, R.trigger.priority, 0, 99);
		r.integer(rt, "acquire_priority", rp, R.acquire.priority, 0, 99);
		r.integer(rt, "process_priority", rp, R.process.priority, 0, 99);
		r.integer(rt, "trigger_cpu", rp, R.trigger.cpu, -1, 1023);
		r.integer(rt, "acquire_cpu", rp, R.acquire.cpu, -1, 1023);
		r.integer(rt, "process_cpu", rp, R.process.cpu, -1, 1023);

		const cv::FileNode dv = r.section(root, "devices");
		const std::string dp = "devices.";
		r.known(dv, dp, { "retry_initial_ms", "retry_max_ms" });
		r.integer(dv, "retry_initial_ms", dp, c.devices.retryInitialMs, 10, 600000);
		r.integer(dv, "retry_max_ms", dp, c.devices.retryMaxMs, 10, 3600000);

		if (r.failed())
			return bad(error, r.error());
		if (Status s = validateFirmwareConfig(c, path, error); !s)
			return s;
		out = std::move(c);
		return Status::ok();
	} catch (const std::exception &e) {
		return bad(error, path + ": not a valid firmware config: " + common::exceptionText(e));
	}
}

Status saveFirmwareConfig(const std::string &path, const FirmwareConfig &c, std::string *error)
{
	if (Status s = validateFirmwareConfig(c, path, error); !s)
		return s;
	const std::string tmp = path + ".tmp-" + std::to_string(::getpid()) + ".yaml";
	try {
		cv::FileStorage fs(tmp, cv::FileStorage::WRITE);
		if (!fs.isOpened())
			return bad(error, tmp + ": cannot write");
		fs << "board" << boardName(c.board);
		if (!c.rig.empty())
			fs << "rig" << c.rig;
		fs << "trigger"
		   << "{";
		fs << "mode" << (c.trigger.mode == TriggerSettings::Mode::Output ? "output" : "external");
		fs << "rate_num" << int(c.trigger.rateNum) << "rate_den" << int(c.trigger.rateDen);
		fs << "pulse_width_us" << int(c.trigger.pulseWidthUs);
		fs << "gpio_chip" << c.trigger.gpioChip << "gpio_line" << int(c.trigger.gpioLine);
		fs << "active_high" << int(c.trigger.activeHigh);
		fs << "}";
		fs << "cameras"
		   << "[";
		for (const CameraDevice &d : c.cameras) {
			fs << "{"
			   << "name" << d.name << "device" << d.device << "trigger_control" << d.triggerControl;
			fs << "trigger_on" << d.triggerOn << "trigger_off" << d.triggerOff;
			fs << "exposure_us" << int(d.exposureUs) << "}";
		}
		fs << "]";
		fs << "outputs"
		   << "{";
		fs << "can"
		   << "{"
		   << "enabled" << int(c.can.enabled);
		fs << "mode" << (c.can.mode == CanOutput::Mode::SocketCan ? "socketcan" : "candump");
		fs << "interface" << c.can.interface << "log_path" << c.can.logPath << "bitrate" << int(c.can.bitrate)
		   << "}";
		fs << "osc"
		   << "{"
		   << "enabled" << int(c.osc.enabled) << "host" << c.osc.host << "port" << int(c.osc.port);
		fs << "multicast" << int(c.osc.multicast) << "multicast_ttl" << int(c.osc.multicastTtl);
		fs << "multicast_interface" << c.osc.multicastInterface;
		fs << "schema" << (c.osc.schema == OscOutput::Schema::Vmc ? "vmc" : "pirouette") << "}";
		fs << "mqtt"
		   << "{"
		   << "enabled" << int(c.mqtt.enabled) << "host" << c.mqtt.host << "port" << int(c.mqtt.port);
		fs << "box_id" << c.mqtt.boxId << "username" << c.mqtt.username << "password_file"
		   << c.mqtt.passwordFile;
		fs << "keepalive_s" << c.mqtt.keepaliveS << "}";
		fs << "}";
		fs << "tracker"
		   << "{"
		   << "model" << c.tracker.model << "slot_a" << c.tracker.slotA << "slot_b" << c.tracker.slotB
		   << "public_key" << c.tracker.publicKey << "particles" << c.tracker.particles << "seed"
		   << double(c.tracker.seed) << "deadline_ms" << c.tracker.deadlineMs << "trial_frames"
		   << int(c.tracker.trialFrames) << "relearn_empty_s" << c.tracker.relearnEmptyS << "}";
		fs << "devices"
		   << "{"
		   << "retry_initial_ms" << int(c.devices.retryInitialMs) << "retry_max_ms" << int(c.devices.retryMaxMs)
		   << "}";
		fs << "sim"
		   << "{"
		   << "clip" << c.sim.clip << "amc" << c.sim.amc << "frames" << double(c.sim.frames)
		   << "background_frames" << c.sim.backgroundFrames << "faults" << c.sim.faults << "shape"
		   << c.sim.shape << "}";
		const RealtimeSettings &R = c.realtime;
		fs << "realtime"
		   << "{"
		   << "enabled" << int(R.enabled) << "lock_memory" << int(R.lockMemory) << "prefault_stack_kib"
		   << int(R.prefaultStackBytes / 1024) << "trigger_priority" << R.trigger.priority << "acquire_priority"
		   << R.acquire.priority << "process_priority" << R.process.priority << "trigger_cpu" << R.trigger.cpu
		   << "acquire_cpu" << R.acquire.cpu << "process_cpu" << R.process.cpu << "}";
		fs.release();
	} catch (const cv::Exception &e) {
		::unlink(tmp.c_str());
		return bad(error, tmp + ": " + e.msg);
	}
	if (::rename(tmp.c_str(), path.c_str()) != 0) {
		::unlink(tmp.c_str());
		return bad(error, path + ": rename failed");
	}
	return Status::ok();
}

bool operator==(const FirmwareConfig &a, const FirmwareConfig &b)
{
	auto camEq = [](const CameraDevice &x, const CameraDevice &y) {
		return x.name == y.name && x.device == y.device && x.triggerControl == y.triggerControl &&
		       x.triggerOn == y.triggerOn && x.triggerOff == y.triggerOff && x.exposureUs == y.exposureUs;
	};
	if (a.cameras.size() != b.cameras.size())
		return false;
	for (size_t i = 0; i < a.cameras.size(); ++i)
		if (!camEq(a.cameras[i], b.cameras[i]))
			return false;
	const auto &t = a.trigger, &u = b.trigger;
	return a.board == b.board && t.mode == u.mode && t.rateNum == u.rateNum && t.rateDen == u.rateDen &&
	       t.pulseWidthUs == u.pulseWidthUs && t.gpioChip == u.gpioChip && t.gpioLine == u.gpioLine &&
	       t.activeHigh == u.activeHigh && a.can.enabled == b.can.enabled && a.can.mode == b.can.mode &&
	       a.can.interface == b.can.interface && a.can.logPath == b.can.logPath && a.can.bitrate == b.can.bitrate &&
	       a.osc.enabled == b.osc.enabled && a.osc.host == b.osc.host && a.osc.port == b.osc.port &&
	       a.osc.multicast == b.osc.multicast && a.osc.multicastTtl == b.osc.multicastTtl &&
	       a.osc.multicastInterface == b.osc.multicastInterface && a.osc.schema == b.osc.schema &&
	       a.mqtt.enabled == b.mqtt.enabled && a.mqtt.host == b.mqtt.host && a.mqtt.port == b.mqtt.port &&
	       a.mqtt.boxId == b.mqtt.boxId && a.mqtt.username == b.mqtt.username &&
	       a.mqtt.passwordFile == b.mqtt.passwordFile && a.mqtt.keepaliveS == b.mqtt.keepaliveS &&
	       a.tracker.model == b.tracker.model && a.tracker.slotA == b.tracker.slotA &&
	       a.tracker.slotB == b.tracker.slotB && a.tracker.publicKey == b.tracker.publicKey &&
	       a.tracker.particles == b.tracker.particles && a.tracker.seed == b.tracker.seed &&
	       a.tracker.deadlineMs == b.tracker.deadlineMs && a.tracker.trialFrames == b.tracker.trialFrames &&
	       a.tracker.relearnEmptyS == b.tracker.relearnEmptyS &&
	       a.devices.retryInitialMs == b.devices.retryInitialMs && a.devices.retryMaxMs == b.devices.retryMaxMs &&
	       a.realtime.enabled == b.realtime.enabled && a.realtime.lockMemory == b.realtime.lockMemory &&
	       a.realtime.prefaultStackBytes == b.realtime.prefaultStackBytes &&
	       a.realtime.trigger.priority == b.realtime.trigger.priority &&
	       a.realtime.acquire.priority == b.realtime.acquire.priority &&
	       a.realtime.process.priority == b.realtime.process.priority &&
	       a.realtime.trigger.cpu == b.realtime.trigger.cpu && a.realtime.acquire.cpu == b.realtime.acquire.cpu &&
	       a.realtime.process.cpu == b.realtime.process.cpu && a.rig == b.rig && a.sim.clip == b.sim.clip &&
	       a.sim.amc == b.sim.amc && a.sim.frames == b.sim.frames &&
	       a.sim.backgroundFrames == b.sim.backgroundFrames && a.sim.faults == b.sim.faults &&
	       a.sim.shape == b.sim.shape;
}

} // namespace pirouette::firmware
