// SPDX-License-Identifier: Apache-2.0
// The box side of `pirouette firmware`, no host-only libraries (so it runs on
// aarch64/armhf under qemu too): the linux board against the fake V4L2 device
// and a fake GPIO line (pixel-format negotiation, YUYV -> RGB24, refusals
// that name the device), and runFirmware() on the simulated rig (hal_sim)
// with the model-image signature checked against tracker.public_key.
#include "roots/board.h"

#include <linux/videodev2.h>
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/image/image.h"
#include "pirouette/model/model.h"
#include "pirouette/v4l2/camera.h"

#include "../hal/gpiod/quiet_line.h"
#include "../hal/sim/sim_test_util.h"
#include "../hal/v4l2/fake_v4l2_device.h"
#include "config.h"
#include "roots/device_retry.h"

using namespace pirouette;

namespace {

std::string tmp(const char *name) { return testing::TempDir() + "/fwboard_" + name + "_" + std::to_string(::getpid()); }

using FakeLine = gpiod::test::QuietLine;

struct LinuxRig {
	firmware::FirmwareConfig cfg;
	common::Rig rig = sim::test::smallRig(1, 320, 240);
	LinuxRig()
	{
		cfg.board = firmware::Board::Linux;
		firmware::CameraDevice d;
		d.name = rig.cameras[0].name;
		d.device = "/dev/video0"; // the fake's path
		cfg.cameras.push_back(d);
	}
};

TEST(LinuxBoard, YuyvCameraIsConvertedToRgb24)
{
	v4l2::test::FakeV4l2Device dev; // offers YUYV, GREY, MJPEG
	FakeLine line;
	LinuxRig r;
	std::string err;
	firmware::BoardIo io;
	auto root = firmware::makeLinuxBoard(dev, line);
	ASSERT_TRUE(root->build(r.cfg, r.rig, {}, io, &err)) << err;
	EXPECT_EQ(dev.fmtFourcc, uint32_t(V4L2_PIX_FMT_YUYV));
	EXPECT_EQ(io.cameraNames[0], "c0=/dev/video0 (YUYV->RGB)");
	for (int k = 0; k < 2; ++k) {
		hal::FrameBuffer f;
		ASSERT_TRUE(io.cameras[0]->dequeue(f, 0));
		EXPECT_EQ(f.format, hal::PixelFormat::Rgb24);
		EXPECT_EQ(f.width, 320u);
		EXPECT_EQ(f.height, 240u);
		EXPECT_EQ(f.stride, 320u * 3);
		ASSERT_EQ(f.bytes, size_t(320) * 240 * 3);
		// The fake fills frame n with the byte n: Y = U = V = n.
		const uint8_t v = uint8_t(f.sequence);
		const uint8_t yuyv[4] = { v, v, v, v };
		uint8_t want[6];
		v4l2::yuyvToRgb(yuyv, 2, 1, 4, want);
		EXPECT_EQ(std::vector<uint8_t>(f.data, f.data + 3), std::vector<uint8_t>(want, want + 3))
			<< "frame " << k;
		EXPECT_EQ(std::vector<uint8_t>(f.data + f.bytes - 3, f.data + f.bytes),
			  std::vector<uint8_t>(want + 3, want + 6));
		EXPECT_EQ(dev.queued() + dev.done(), size_t(dev.bufferCount())) << "YUYV buffer went back at once";
		ASSERT_TRUE(io.cameras[0]->release(f));
		EXPECT_FALSE(io.cameras[0]->release(f)) << "a second release is refused";
	}
}

TEST(LinuxBoard, TakesRgbOrBgrAsItComesWhenOffered)
{
	for (uint32_t native : { uint32_t(V4L2_PIX_FMT_RGB24), uint32_t(V4L2_PIX_FMT_BGR24) }) {
		v4l2::test::FakeV4l2Device dev;
		dev.formats = { V4L2_PIX_FMT_YUYV, native };
		FakeLine line;
		LinuxRig r;
		std::string err;
		firmware::BoardIo io;
		auto root = firmware::makeLinuxBoard(dev, line);
		ASSERT_TRUE(root->build(r.cfg, r.rig, {}, io, &err)) << err;
		EXPECT_EQ(dev.fmtFourcc, native);
		EXPECT_EQ(io.cameraNames[0], "c0=/dev/video0");
		hal::FrameBuffer f;
		ASSERT_TRUE(io.cameras[0]->dequeue(f, 0));
		EXPECT_EQ(f.format, native == V4L2_PIX_FMT_RGB24 ? hal::PixelFormat::Rgb24 : hal::PixelFormat::Bgr24);
		EXPECT_EQ(f.stride, 320u * 3);
		ASSERT_TRUE(io.cameras[0]->release(f));
	}
}

// A camera the board cannot use is not the end of the run: the board is
// built without it (the status says "reconnecting") and the reason is in the
// camera's report name.
bool reconnecting(const firmware::BoardIo &io, int c)
{
	return io.retrying[size_t(c)] && io.retrying[size_t(c)]->deviceState() == hal::DeviceState::Reconnecting;
}

TEST(LinuxBoard, CameraWithoutUsableFormatIsNamedWithWhatItOffers)
{
	v4l2::test::FakeV4l2Device dev;
	dev.formats = { V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_MJPEG };
	FakeLine line;
	LinuxRig r;
	std::string err;
	firmware::BoardIo io;
	auto root = firmware::makeLinuxBoard(dev, line);
	ASSERT_TRUE(root->build(r.cfg, r.rig, {}, io, &err)) << err;
	const std::string &name = io.cameraNames[0];
	EXPECT_NE(name.find("camera c0 (/dev/video0): offers GREY, MJPG;"), std::string::npos) << name;
	EXPECT_NE(name.find("YUYV"), std::string::npos) << name;
	EXPECT_TRUE(reconnecting(io, 0));
	EXPECT_EQ(dev.openFds, 0) << "a refused device is closed until the next try";
	hal::FrameBuffer f;
	EXPECT_EQ(io.cameras[0]->dequeue(f, 0).code(), -ENODEV) << "a missing camera gives no frame, at once";
}

TEST(LinuxBoard, WrongSizeAndEnumFailureAreNamed)
{
	v4l2::test::FakeV4l2Device dev;
	dev.sizes = { { 640, 480 } };
	FakeLine line;
	LinuxRig r;
	std::string err;
	firmware::BoardIo io;
	auto root = firmware::makeLinuxBoard(dev, line);
	ASSERT_TRUE(root->build(r.cfg, r.rig, {}, io, &err)) << err;
	EXPECT_NE(io.cameraNames[0].find("camera c0 (/dev/video0): configure 320x240 YUYV"), std::string::npos)
		<< io.cameraNames[0];
	EXPECT_TRUE(reconnecting(io, 0));

	v4l2::test::FakeV4l2Device dev2;
	dev2.failNext(VIDIOC_ENUM_FMT, EIO);
	firmware::BoardIo io2;
	auto root2 = firmware::makeLinuxBoard(dev2, line);
	ASSERT_TRUE(root2->build(r.cfg, r.rig, {}, io2, &err)) << err;
	EXPECT_NE(io2.cameraNames[0].find("VIDIOC_ENUM_FMT"), std::string::npos) << io2.cameraNames[0];
	EXPECT_TRUE(reconnecting(io2, 0));
}

TEST(LinuxBoard, MissingDevicesStartTheBoxDegradedAndBadConfigIsAnError)
{
	firmware::FirmwareConfig cfg;
	cfg.board = firmware::Board::Linux;
	cfg.trigger.gpioChip = "pirouette-no-such-chip";
	common::Rig rig = sim::test::smallRig(1, 320, 240);
	firmware::CameraDevice d;
	d.name = rig.cameras[0].name;
	d.device = "/dev/pirouette-no-such-video";
	cfg.cameras.push_back(d);
	std::string err;
	{
		firmware::BoardIo io;
		auto root = firmware::makeLinuxBoard();
		ASSERT_TRUE(root->build(cfg, rig, {}, io, &err)) << err;
		EXPECT_NE(io.cameraNames[0].find("/dev/pirouette-no-such-video"), std::string::npos)
			<< io.cameraNames[0];
		EXPECT_TRUE(reconnecting(io, 0));
		ASSERT_TRUE(io.triggerState);
		EXPECT_EQ(io.triggerState(), hal::DeviceState::Reconnecting) << "no GPIO chip: the trigger retries";
	}
	// An invalid trigger setting is still an error (it cannot get better).
	FakeLine line;
	v4l2::test::FakeV4l2Device dev;
	cfg.cameras[0].device = "/dev/video0";
	cfg.trigger.pulseWidthUs = 40000; // longer than the 33 ms period
	{
		firmware::BoardIo io;
		EXPECT_FALSE(firmware::makeLinuxBoard(dev, line)->build(cfg, rig, {}, io, &err));
		EXPECT_NE(err.find("pulse width"), std::string::npos) << err;
	}
	cfg.trigger.pulseWidthUs = 1000;
	// A rig camera without a device entry is named too.
	cfg.cameras[0].name = "other";
	err.clear();
	firmware::BoardIo io;
	EXPECT_FALSE(firmware::makeLinuxBoard(dev, line)->build(cfg, rig, {}, io, &err));
	EXPECT_NE(err.find("rig camera 'c0' has no device"), std::string::npos) << err;
}

// ---- runFirmware on the simulated rig: the model-image signature ----

std::string hex(const uint8_t *p, size_t n)
{
	std::string s;
	char b[3];
	for (size_t i = 0; i < n; ++i) {
		snprintf(b, sizeof(b), "%02x", p[i]);
		s += b;
	}
	return s;
}

class SignedModel : public ::testing::Test
{
protected:
	void SetUp() override
	{
		image::generateKeyPair(pk_, sk_);
		uint8_t otherPk[image::kPublicKeySize];
		image::generateKeyPair(otherPk, otherSk_);
		ASSERT_TRUE(write(signed_, sk_));
		ASSERT_TRUE(write(unsigned_, nullptr));
		ASSERT_TRUE(write(otherSigned_, otherSk_));
		FILE *f = fopen(keyFile_.c_str(), "w");
		ASSERT_NE(f, nullptr);
		fprintf(f, "%s\n", hex(pk_, sizeof(pk_)).c_str());
		fclose(f);
	}
	void TearDown() override
	{
		for (const std::string &p : { signed_, unsigned_, otherSigned_, keyFile_ })
			::unlink(p.c_str());
	}
	static testing::AssertionResult write(const std::string &path, const uint8_t *sk)
	{
		model::WriteOptions o;
		o.secretKey = sk;
		o.createdUnixSeconds = 1;
		image::Diagnostic why;
		if (model::writeModelImage(model::exampleModel(), path, o, &why))
			return testing::AssertionSuccess();
		return testing::AssertionFailure() << path << ": " << why.message();
	}
	// Two frame sets of the simulated rig (background), no outputs.
	bool run(const std::string &model, const std::string &key, firmware::RunReport &rep, std::string &err)
	{
		sim::SimWorld world;
		sim::test::WalkerSource src;
		const common::Rig rig = sim::test::smallRig(2, 96, 72);
		if (!world.init(rig, sim::SimConfig{}, &src))
			return false;
		sim::test::startAll(world);
		hal::MonotonicClock perf;
		firmware::BoardIo io;
		io.trigger = &world.trigger();
		io.cameraCount = 2;
		for (int c = 0; c < 2; ++c)
			io.cameras[size_t(c)] = &world.camera(c);
		io.clock = &world.clock();
		io.perfClock = &perf;
		firmware::FirmwareConfig cfg;
		cfg.tracker.model = model;
		cfg.tracker.publicKey = key;
		cfg.tracker.particles = 20;
		firmware::RunOptions opts;
		opts.frames = 2;
		return firmware::runFirmware(cfg, rig, opts, io, rep, &err);
	}

	uint8_t pk_[image::kPublicKeySize]{}, sk_[image::kSecretKeySize]{}, otherSk_[image::kSecretKeySize]{};
	std::string signed_ = tmp("signed.pmdl"), unsigned_ = tmp("unsigned.pmdl"), otherSigned_ = tmp("other.pmdl");
	std::string keyFile_ = tmp("model.pub");
};

TEST_F(SignedModel, SignedImageRunsWithTheKeyAsHexOrFile)
{
	for (const std::string &key : { hex(pk_, sizeof(pk_)), keyFile_ }) {
		firmware::RunReport rep;
		std::string err;
		ASSERT_TRUE(run(signed_, key, rep, err)) << err;
		EXPECT_TRUE(rep.signatureChecked);
		EXPECT_EQ(rep.frames, 2u);
		EXPECT_NE(firmware::formatReport(rep).find("(signature ok)"), std::string::npos);
	}
}

TEST_F(SignedModel, WithAKeyUnsignedAndWronglySignedImagesAreRefused)
{
	firmware::RunReport rep;
	std::string err;
	EXPECT_FALSE(run(unsigned_, keyFile_, rep, err));
	EXPECT_NE(err.find(unsigned_), std::string::npos) << err;
	EXPECT_NE(err.find("unsigned"), std::string::npos) << err;
	EXPECT_NE(err.find("tracker.public_key"), std::string::npos) << err;
	EXPECT_EQ(rep.frames, 0u) << "refused before tracking";

	err.clear();
	EXPECT_FALSE(run(otherSigned_, keyFile_, rep, err));
	EXPECT_NE(err.find(otherSigned_), std::string::npos) << err;
	EXPECT_NE(err.find("signature"), std::string::npos) << err;
	EXPECT_EQ(rep.frames, 0u);
}

TEST_F(SignedModel, WithoutAKeyAnyValidImageRunsUnchecked)
{
	firmware::RunReport rep;
	std::string err;
	ASSERT_TRUE(run(unsigned_, "", rep, err)) << err;
	EXPECT_FALSE(rep.signatureChecked);
	EXPECT_NE(firmware::formatReport(rep).find("(unsigned/unchecked)"), std::string::npos);
}

TEST_F(SignedModel, BadKeyValueIsNamed)
{
	firmware::RunReport rep;
	std::string err;
	EXPECT_FALSE(run(signed_, "/nonexistent/model.pub", rep, err));
	EXPECT_NE(err.find("tracker.public_key: '/nonexistent/model.pub'"), std::string::npos) << err;
	const std::string shortKey = tmp("short.pub");
	FILE *f = fopen(shortKey.c_str(), "w");
	ASSERT_NE(f, nullptr);
	fputs("abcd\n", f);
	fclose(f);
	err.clear();
	EXPECT_FALSE(run(signed_, shortKey, rep, err));
	EXPECT_NE(err.find("64 hex digits"), std::string::npos) << err;
	::unlink(shortKey.c_str());
}

} // namespace
