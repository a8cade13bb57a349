// SPDX-License-Identifier: Apache-2.0
// The box keeps running, degraded, when devices go: runFirmware() on the
// linux board (LoopRunner, real time) over fakes at the system-call
// boundary -- two fake V4L2 devices behind one V4l2Io that can unplug each,
// a GPIO line that takes every request, a fake CAN socket that can go down.
// Mid-run one camera and the CAN interface vanish: the 1 Hz status says so
// (camera "reconnecting", CAN "down", state degraded) while poses keep
// coming; when they return the status shows them back, reconnected once.
// Every record that saw frames carries the period's stage times.
#include <linux/videodev2.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/model/model.h"
#include "pirouette/socketcan/can_io.h"
#include "pirouette/socketcan/encoder.h"

#include "../hal/gpiod/quiet_line.h"
#include "../hal/sim/sim_test_util.h"
#include "../hal/v4l2/fake_v4l2_device.h"
#include "config.h"
#include "roots/board.h"

using namespace pirouette;

namespace {

// Several fake devices behind one V4l2Io, routed by path on open() and by
// fd afterwards; unplug(i) makes every call on device i fail as the kernel
// does for a vanished device (ENODEV; open: ENOENT). Closes always reach the
// fake, so it frees what the camera had.
class UnpluggableIo final : public v4l2::V4l2Io
{
public:
	explicit UnpluggableIo(std::vector<v4l2::test::FakeV4l2Device *> devs) : devs_(std::move(devs)) {}
	void unplug(int i, bool gone) { gone_[size_t(i)].store(gone); }

	int open(const char *path, int flags) override
	{
		for (size_t i = 0; i < devs_.size(); ++i) {
			if (devs_[i]->paths.front() != path)
				continue;
			if (gone_[i].load())
				return -ENOENT;
			const int inner = devs_[i]->open(path, flags);
			if (inner < 0)
				return inner;
			std::lock_guard<std::mutex> lock(m_);
			const int fd = next_++;
			fds_[fd] = { int(i), inner };
			return fd;
		}
		return -ENOENT;
	}
	int close(int fd) override
	{
		Route r;
		{
			std::lock_guard<std::mutex> lock(m_);
			auto it = fds_.find(fd);
			if (it == fds_.end())
				return -EBADF;
			r = it->second;
			fds_.erase(it);
		}
		return devs_[size_t(r.dev)]->close(r.fd);
	}
	int ioctl(int fd, unsigned long request, void *arg) override
	{
		const Route r = route(fd);
		if (r.dev < 0)
			return -EBADF;
		if (gone_[size_t(r.dev)].load())
			return -ENODEV;
		return devs_[size_t(r.dev)]->ioctl(r.fd, request, arg);
	}
	void *mmap(size_t length, int fd, off_t offset) override
	{
		const Route r = route(fd);
		if (r.dev < 0 || gone_[size_t(r.dev)].load())
			return nullptr;
		void *p = devs_[size_t(r.dev)]->mmap(length, r.fd, offset);
		if (p) {
			std::lock_guard<std::mutex> lock(m_);
			maps_[p] = r.dev;
		}
		return p;
	}
	int munmap(void *addr, size_t length) override
	{
		int dev = 0;
		{
			std::lock_guard<std::mutex> lock(m_);
			auto it = maps_.find(addr);
			if (it == maps_.end())
				return -EINVAL;
			dev = it->second;
			maps_.erase(it);
		}
		return devs_[size_t(dev)]->munmap(addr, length);
	}
	int poll(int fd, short events, int64_t timeoutNs) override
	{
		const Route r = route(fd);
		if (r.dev < 0)
			return -EBADF;
		if (gone_[size_t(r.dev)].load())
			return -ENODEV;
		return devs_[size_t(r.dev)]->poll(r.fd, events, timeoutNs);
	}

private:
	struct Route {
		int dev = -1, fd = -1;
	};
	Route route(int fd)
	{
		std::lock_guard<std::mutex> lock(m_);
		auto it = fds_.find(fd);
		return it == fds_.end() ? Route{} : it->second;
	}
	std::vector<v4l2::test::FakeV4l2Device *> devs_;
	std::array<std::atomic<bool>, 4> gone_{};
	std::mutex m_;
	std::map<int, Route> fds_;
	std::map<void *, int> maps_;
	int next_ = 100;
};

// A CAN_RAW socket that takes every frame while the interface is up.
class SwitchableCanIo final : public socketcan::CanIo
{
public:
	std::atomic<bool> up{ true };
	std::atomic<uint64_t> poseHeaders{ 0 }, statusFrames{ 0 }, opens{ 0 };
	int open(const char *) override
	{
		opens++;
		return up.load() ? 7 : -ENODEV;
	}
	int close(int) override { return 0; }
	int write(int, const socketcan::CanFrame &f) override
	{
		if (!up.load())
			return -ENETDOWN;
		if (f.id == socketcan::kIdHeader)
			poseHeaders++;
		if (f.id == socketcan::kIdStatus)
			statusFrames++;
		return 0;
	}
	int read(int, socketcan::CanFrame &, bool &) override { return 0; }
};

TEST(Degraded, CameraAndCanVanishMidRunPosesKeepFlowingStatusShowsItAndTheRecovery)
{
	v4l2::test::FakeV4l2Device dev0, dev1;
	dev1.paths = { "/dev/video1" };
	for (auto *d : { &dev0, &dev1 }) {
		d->formats = { V4L2_PIX_FMT_YUYV };
		d->monotonic = false; // stamped at dequeue, i.e. on the real clock of the run
	}
	UnpluggableIo io4l({ &dev0, &dev1 });
	gpiod::test::QuietLine line;
	SwitchableCanIo can;

	const common::Rig rig = sim::test::smallRig(2, 320, 240);
	firmware::FirmwareConfig cfg;
	cfg.board = firmware::Board::Linux;
	for (int c = 0; c < 2; ++c) {
		firmware::CameraDevice d;
		d.name = rig.cameras[size_t(c)].name;
		d.device = c == 0 ? "/dev/video0" : "/dev/video1";
		cfg.cameras.push_back(d);
	}
	cfg.can.enabled = true;
	cfg.can.mode = firmware::CanOutput::Mode::SocketCan;
	cfg.can.interface = "can0";
	cfg.devices.retryInitialMs = 100;
	cfg.devices.retryMaxMs = 400;
	cfg.tracker.particles = 50;
	cfg.tracker.model = testing::TempDir() + "/degraded_" + std::to_string(::getpid()) + ".pmdl";
	image::Diagnostic why;
	ASSERT_TRUE(model::writeModelImage(model::exampleModel(), cfg.tracker.model, {}, &why)) << why.message();

	firmware::BoardIo io;
	std::string err;
	auto root = firmware::makeLinuxBoard(io4l, line);
	ASSERT_TRUE(root->build(cfg, rig, {}, io, &err)) << err;
	io.canIo = &can;

	// The scenario runs on the status records: records 0-2 healthy, camera
	// c1 and can0 go after record 2 and come back after record 6; the run
	// stops after record 11.
	std::atomic<bool> stop{ false };
	std::vector<hal::StatusRecord> recs;
	std::vector<uint64_t> headersAt;
	firmware::RunOptions opts;
	opts.stop = &stop;
	opts.onStatus = [&](const hal::StatusRecord &r) {
		recs.push_back(r);
		headersAt.push_back(can.poseHeaders.load());
		const size_t k = recs.size() - 1;
		if (k == 2) {
			io4l.unplug(1, true);
			can.up = false;
		}
		if (k == 6) {
			io4l.unplug(1, false);
			can.up = true;
		}
		if (k == 11)
			stop = true;
	};
	firmware::RunReport rep;
	ASSERT_TRUE(firmware::runFirmware(cfg, rig, opts, io, rep, &err)) << err;
	::unlink(cfg.tracker.model.c_str());
	ASSERT_GE(recs.size(), 12u);

	auto show = [&](size_t k) {
		const hal::StatusRecord &r = recs[k];
		return "record " + std::to_string(k) + ": state " + hal::boxStateName(r.state) + ", c1 " +
		       hal::deviceStateName(r.cameras[1].device) + (r.cameras[1].present ? " present" : " absent") +
		       ", can " + std::to_string(r.canState) + ", frames " + std::to_string(r.frames) + ", fps " +
		       std::to_string(r.fps);
	};
	for (size_t k = 0; k < recs.size(); ++k)
		std::printf("%s\n", show(k).c_str());
	// Healthy before the loss.
	EXPECT_EQ(recs[2].cameras[1].device, hal::DeviceState::Ok) << show(2);
	EXPECT_EQ(recs[2].canState, 0) << show(2);
	// During the outage (records 4..6: a full period after the loss): the
	// status says which devices are missing, the box is degraded, and frame
	// sets are processed at the trigger rate with the camera it has.
	for (size_t k = 4; k <= 6; ++k) {
		const hal::StatusRecord &r = recs[k];
		EXPECT_EQ(r.state, hal::BoxState::Degraded) << show(k);
		EXPECT_EQ(r.cameras[1].device, hal::DeviceState::Reconnecting) << show(k);
		EXPECT_FALSE(r.cameras[1].present) << show(k);
		EXPECT_EQ(r.cameras[0].device, hal::DeviceState::Ok) << show(k);
		EXPECT_TRUE(r.cameras[0].present) << show(k);
		EXPECT_EQ(r.canState, 4) << "CAN interface down: " << show(k);
		EXPECT_GT(r.frames, recs[k - 1].frames) << "poses keep flowing: " << show(k);
		EXPECT_GT(r.fps, 15.f) << show(k);
	}
	// Back: reconnected once, present, CAN up and pose frames on it again.
	for (size_t k = 9; k < recs.size(); ++k) {
		const hal::StatusRecord &r = recs[k];
		EXPECT_EQ(r.cameras[1].device, hal::DeviceState::Ok) << show(k);
		EXPECT_TRUE(r.cameras[1].present) << show(k);
		EXPECT_EQ(r.cameras[1].reconnects, 1u) << show(k);
		EXPECT_EQ(r.canState, 0) << show(k);
		EXPECT_NE(r.state, hal::BoxState::Degraded) << show(k);
		EXPECT_GT(r.frames, recs[k - 1].frames) << show(k);
	}
	EXPECT_GT(headersAt.back(), headersAt[8]) << "poses reach the CAN bus again";
	// The per-stage times of each period (the loop's histograms): a record
	// that saw frames has an acquire, evidence and frame time; the frame
	// (predict .. publish) holds the evidence stage, so its median is not
	// below the evidence median; p99 never below p50.
	for (size_t k = 1; k < recs.size(); ++k) {
		const hal::StatusRecord &r = recs[k];
		if (r.frames == recs[k - 1].frames)
			continue;
		const hal::StageHealth &acq = r.stages[0], &ev = r.stages[2], &frame = r.stages[5];
		std::printf("record %zu: acquire %.3f/%.3f evidence %.3f/%.3f frame %.3f/%.3f ms (p50/p99)\n", k,
			    double(acq.p50Ms), double(acq.p99Ms), double(ev.p50Ms), double(ev.p99Ms),
			    double(frame.p50Ms), double(frame.p99Ms));
		EXPECT_GT(acq.p50Ms, 0.f) << show(k);
		EXPECT_GT(ev.p50Ms, 0.f) << show(k);
		EXPECT_GT(frame.p50Ms, 0.f) << show(k);
		EXPECT_GE(frame.p50Ms, ev.p50Ms) << show(k);
		for (int i = 0; i < hal::StatusRecord::kStages; ++i)
			EXPECT_GE(r.stages[i].p99Ms, r.stages[i].p50Ms) << hal::kStageNames[i] << ", " << show(k);
	}
	{
		char json[hal::kStatusJsonMax];
		ASSERT_GT(hal::formatStatusJson(recs.back(), "box", json, sizeof(json)), 0);
		const std::string j = json;
		const std::string key = "\"frame\":{\"p50\":";
		const size_t at = j.find(key);
		ASSERT_NE(at, std::string::npos) << j;
		EXPECT_GT(std::atof(j.c_str() + at + key.size()), 0.0) << "JSON frame p50: " << j.substr(at, 40);
	}
	EXPECT_EQ(rep.cameraLosses, 1u);
	EXPECT_EQ(rep.cameraReconnects, 1u);
	EXPECT_GE(can.opens.load(), 2u) << "the interface was reopened";
}

TEST(Degraded, EverythingMissingAtStartRunsInNoTriggerWithoutSpinningThenComesUp)
{
	v4l2::test::FakeV4l2Device dev0, dev1;
	dev1.paths = { "/dev/video1" };
	for (auto *d : { &dev0, &dev1 }) {
		d->formats = { V4L2_PIX_FMT_YUYV };
		d->monotonic = false;
	}
	UnpluggableIo io4l({ &dev0, &dev1 });
	io4l.unplug(0, true);
	io4l.unplug(1, true);
	// A GPIO chip that is not there until `present` is set.
	struct LateLine final : gpiod::test::QuietLine {
		std::atomic<bool> present{ false };
		int requestOutput(const char *, unsigned, bool, int) override { return present ? 0 : -ENOENT; }
	} line;
	SwitchableCanIo can;
	can.up = false;

	const common::Rig rig = sim::test::smallRig(2, 320, 240);
	firmware::FirmwareConfig cfg;
	cfg.board = firmware::Board::Linux;
	for (int c = 0; c < 2; ++c) {
		firmware::CameraDevice d;
		d.name = rig.cameras[size_t(c)].name;
		d.device = c == 0 ? "/dev/video0" : "/dev/video1";
		cfg.cameras.push_back(d);
	}
	cfg.can.enabled = true;
	cfg.can.mode = firmware::CanOutput::Mode::SocketCan;
	cfg.devices.retryInitialMs = 100;
	cfg.devices.retryMaxMs = 400;
	cfg.tracker.particles = 50;
	cfg.tracker.model = testing::TempDir() + "/degraded2_" + std::to_string(::getpid()) + ".pmdl";
	image::Diagnostic why;
	ASSERT_TRUE(model::writeModelImage(model::exampleModel(), cfg.tracker.model, {}, &why)) << why.message();

	firmware::BoardIo io;
	std::string err;
	auto root = firmware::makeLinuxBoard(io4l, line, 200'000'000);
	ASSERT_TRUE(root->build(cfg, rig, {}, io, &err)) << err;
	io.canIo = &can;
	std::atomic<bool> stop{ false };
	std::vector<hal::StatusRecord> recs;
	firmware::RunOptions opts;
	opts.stop = &stop;
	opts.onStatus = [&](const hal::StatusRecord &r) {
		recs.push_back(r);
		if (recs.size() == 3) {
			line.present = true;
			io4l.unplug(0, false);
			io4l.unplug(1, false);
			can.up = true;
		}
		if (recs.size() == 7)
			stop = true;
	};
	const clock_t cpu0 = clock();
	firmware::RunReport rep;
	ASSERT_TRUE(firmware::runFirmware(cfg, rig, opts, io, rep, &err)) << err;
	const double cpuS = double(clock() - cpu0) / CLOCKS_PER_SEC;
	::unlink(cfg.tracker.model.c_str());
	ASSERT_GE(recs.size(), 7u);
	// Nothing there: no trigger, camera reconnecting, CAN down; the status
	// still goes out every second.
	EXPECT_EQ(recs[1].state, hal::BoxState::NoTrigger);
	EXPECT_EQ(recs[1].trigger, hal::DeviceState::Reconnecting);
	EXPECT_EQ(recs[1].cameras[0].device, hal::DeviceState::Reconnecting);
	EXPECT_EQ(recs[1].cameras[1].device, hal::DeviceState::Reconnecting);
	EXPECT_EQ(recs[1].canState, 4);
	EXPECT_EQ(recs[1].frames, 0u);
	// All there: frames flow from the camera that came late.
	const hal::StatusRecord &last = recs.back();
	EXPECT_EQ(last.trigger, hal::DeviceState::Ok);
	for (int c = 0; c < 2; ++c) {
		EXPECT_EQ(last.cameras[c].device, hal::DeviceState::Ok) << c;
		EXPECT_TRUE(last.cameras[c].present) << c;
		EXPECT_EQ(last.cameras[c].reconnects, 1u) << c;
	}
	EXPECT_EQ(last.canState, 0);
	EXPECT_GT(last.frames, recs[4].frames);
	EXPECT_NE(last.state, hal::BoxState::NoTrigger);
	EXPECT_NE(last.state, hal::BoxState::Degraded);
	// No busy loop while everything was missing (3 s of it, then 4 s of
	// processing 320x240 frames with 50 particles): well under one core.
	std::printf("CPU %.2f s for %zu status periods\n", cpuS, recs.size());
	EXPECT_LT(cpuS, 0.6 * double(recs.size()));
}

} // namespace
