// SPDX-License-Identifier: Apache-2.0
// Bad recordings from outside: timestamps that overflow, go negative or
// backwards; ground truth that is not finite; images that are FIFOs, claim a
// huge size, are grey or garbage. Each is refused with file and line/field,
// and nothing hangs or throws.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pirouette/common/rig.h"
#include "pirouette/replay/image_file_cv.h"
#include "pirouette/replay/replay.h"

using namespace pirouette;
namespace fs = std::filesystem;

namespace {

class RecordingFiles : public ::testing::Test
{
protected:
	void SetUp() override
	{
		dir_ = testing::TempDir() + "/hal_replay_robust_" + std::to_string(::getpid()) + "_" +
		       ::testing::UnitTest::GetInstance()->current_test_info()->name();
		fs::remove_all(dir_);
		fs::create_directories(dir_ + "/cam0");
		common::Rig rig;
		rig.cameras.push_back(common::lookAtCamera("c0", { 0, 1000, -4000 }, { 0, 1000, 0 }, kW, kH, 60));
		std::string err;
		ASSERT_TRUE(common::saveRig(dir_ + "/rig.yaml", rig, &err)) << err;
	}
	void TearDown() override { fs::remove_all(dir_); }

	// frames.csv with the given data rows; returns the open() error ("" if ok).
	std::string openWith(const std::string &rows)
	{
		std::ofstream(dir_ + "/frames.csv")
			<< "frame,trigger_seq,trigger_ns,background,cam0_ns,cam0_dropped,cam0_flags\n"
			<< rows;
		replay::Recording rec;
		std::string err;
		return rec.open(dir_, &err) ? "" : err;
	}

	static constexpr int kW = 32, kH = 24;
	std::string dir_;
};

TEST_F(RecordingFiles, TimestampsOverflowNegativeAndBackwardsAreRefusedWithTheLine)
{
	EXPECT_EQ(openWith("0,0,1000,0,1000,0,0\n1,1,2000,0,2000,0,0\n2,2,3000,0,-1,1,0\n"), "");
	// Overflows int64: strtoll would clamp it to INT64_MAX.
	std::string e = openWith("0,0,1000,0,1000,0,0\n1,1,99999999999999999999,0,2000,0,0\n");
	EXPECT_NE(e.find("frames.csv:3: trigger_ns"), std::string::npos) << e;
	e = openWith("0,0,-5,0,1000,0,0\n");
	EXPECT_NE(e.find("frames.csv:2: trigger_ns"), std::string::npos) << e;
	e = openWith("0,0,5000,0,5000,0,0\n1,1,4000,0,4000,0,0\n");
	EXPECT_NE(e.find("frames.csv:3: trigger_ns: 4000 is not after the previous row's 5000"), std::string::npos)
		<< e;
	e = openWith("0,0,5000,0,5000,0,0\n1,1,5000,0,5000,0,0\n");
	EXPECT_NE(e.find("frames.csv:3: trigger_ns"), std::string::npos) << e;
	// Camera timestamps: -1 exactly when dropped, never negative otherwise.
	e = openWith("0,0,1000,0,-7,0,0\n");
	EXPECT_NE(e.find("frames.csv:2: cam0_ns"), std::string::npos) << e;
	e = openWith("0,0,1000,0,1000,1,0\n");
	EXPECT_NE(e.find("frames.csv:2: cam0_ns: expected -1"), std::string::npos) << e;
	e = openWith("0,0,1000,0,99999999999999999999,0,0\n");
	EXPECT_NE(e.find("frames.csv:2: cam0_ns"), std::string::npos) << e;
	// Beyond 2^62: mapping onto the replay clock could overflow.
	e = openWith("0,0,9223372036854775806,0,1000,0,0\n");
	EXPECT_NE(e.find("frames.csv:2: trigger_ns"), std::string::npos) << e;
}

TEST_F(RecordingFiles, GroundTruthMustBeFiniteAndEachJointOncePerFrame)
{
	ASSERT_EQ(openWith("0,0,1000,0,1000,0,0\n"), "");
	replay::Recording rec;
	ASSERT_TRUE(rec.open(dir_));
	std::array<const char *, 15> names{};
	const char *n[15] = { "pelvis", "thorax", "head", "a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "k", "l" };
	for (int i = 0; i < 15; ++i)
		names[size_t(i)] = n[i];
	auto load = [&](const std::string &rows) {
		std::ofstream(dir_ + "/groundtruth.csv") << "frame,joint,x,y,z\n" << rows;
		std::vector<replay::GroundTruthFrame> gt;
		std::string err;
		return rec.loadGroundTruth(names, gt, &err) ? std::string() : err;
	};
	EXPECT_EQ(load("0,pelvis,1,2,3\n0,head,4,5,6\n"), "");
	std::string e = load("0,pelvis,nan,2,3\n");
	EXPECT_NE(e.find("groundtruth.csv:2: x/y/z: expected finite numbers"), std::string::npos) << e;
	e = load("0,pelvis,1,inf,3\n");
	EXPECT_NE(e.find("groundtruth.csv:2"), std::string::npos) << e;
	e = load("0,pelvis,1,1e300,3\n");
	EXPECT_NE(e.find("groundtruth.csv:2"), std::string::npos) << e;
	e = load("0,pelvis,1,2,3\n0,pelvis,1,2,3\n");
	EXPECT_NE(e.find("groundtruth.csv:3: joint: 'pelvis' appears twice"), std::string::npos) << e;
}

TEST_F(RecordingFiles, ImagesAreReadOnlyAsRegularFilesOfTheRigSize)
{
	const std::string data = PIROUETTE_TEST_DATA_DIR "/replay/";
	cv::Mat img;
	std::string err;
	// A FIFO without a writer: refused at once (a blocking open would hang:
	// the alarm turns that into a failure instead of a stuck test).
	alarm(20);
	const std::string fifo = dir_ + "/fifo.png";
	ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
	EXPECT_FALSE(replay::readImage(fifo, kW, kH, img, &err));
	EXPECT_NE(err.find("not a regular file"), std::string::npos) << err;
	replay::PngInfo info;
	EXPECT_FALSE(replay::probePng(fifo, info, &err));
	alarm(0);
	// A directory in place of an image.
	EXPECT_FALSE(replay::readImage(dir_ + "/cam0", kW, kH, img, &err));
	EXPECT_NE(err.find("not a regular file"), std::string::npos) << err;
	// A header claiming 100000 x 100000: refused from the header, never decoded.
	EXPECT_FALSE(replay::readImage(data + "huge_header.png", 100, 100, img, &err));
	EXPECT_NE(err.find("PNG header says 100000x100000, the rig's camera is 100x100"), std::string::npos) << err;
	// Garbage.
	std::ofstream(dir_ + "/junk.png") << "not a png at all";
	EXPECT_FALSE(replay::readImage(dir_ + "/junk.png", kW, kH, img, &err));
	EXPECT_NE(err.find("no PNG signature"), std::string::npos) << err;
	// A truncated PNG: right header, data cut off.
	cv::Mat colour(kH, kW, CV_8UC3, cv::Scalar(10, 20, 30));
	ASSERT_TRUE(cv::imwrite(dir_ + "/ok.png", colour));
	{
		std::ifstream in(dir_ + "/ok.png", std::ios::binary);
		std::string bytes((std::istreambuf_iterator<char>(in)), {});
		std::ofstream(dir_ + "/cut.png", std::ios::binary) << bytes.substr(0, 40);
	}
	EXPECT_FALSE(replay::readImage(dir_ + "/cut.png", kW, kH, img, &err));
	EXPECT_NE(err.find("cut.png: cannot decode"), std::string::npos) << err;
	// Good colour and grey images decode; grey is reported by the probe.
	ASSERT_TRUE(replay::readImage(dir_ + "/ok.png", kW, kH, img, &err)) << err;
	EXPECT_EQ(img.channels(), 3);
	EXPECT_EQ(img.at<cv::Vec3b>(0, 0)[2], 30);
	ASSERT_TRUE(replay::readImage(data + "grey_320x240.png", 320, 240, img, &err)) << err;
	EXPECT_EQ(img.channels(), 1);
	ASSERT_TRUE(replay::probePng(data + "grey_320x240.png", info, &err)) << err;
	EXPECT_TRUE(info.grey);
	ASSERT_TRUE(replay::probePng(dir_ + "/ok.png", info, &err)) << err;
	EXPECT_FALSE(info.grey);
	EXPECT_EQ(info.width, uint32_t(kW));
}

TEST_F(RecordingFiles, ReplayCameraCountsRefusedImagesAndGoesOn)
{
	ASSERT_EQ(openWith("0,0,1000,0,1000,0,0\n1,1,2000,0,2000,0,0\n2,2,3000,0,3000,0,0\n"), "");
	cv::Mat colour(kH, kW, CV_8UC3, cv::Scalar(1, 2, 3));
	ASSERT_TRUE(cv::imwrite(dir_ + "/cam0/000000.png", colour));
	ASSERT_EQ(mkfifo((dir_ + "/cam0/000001.png").c_str(), 0600), 0);
	fs::copy_file(PIROUETTE_TEST_DATA_DIR "/replay/huge_header.png", dir_ + "/cam0/000002.png");
	replay::Recording rec;
	ASSERT_TRUE(rec.open(dir_));
	replay::MonotonicClock clock;
	replay::ReplaySession session(rec, clock, replay::Timing::AsFastAsPossible);
	hal::CameraConfig cc;
	cc.width = kW;
	cc.height = kH;
	cc.format = hal::PixelFormat::Rgb24;
	replay::ReplayCamera &cam = session.camera(0);
	ASSERT_TRUE(cam.configure(cc));
	ASSERT_TRUE(cam.start());
	hal::FrameBuffer fb;
	ASSERT_TRUE(cam.dequeue(fb, 0));
	EXPECT_EQ(fb.data[0], 3); // RGB order
	ASSERT_TRUE(cam.release(fb));
	EXPECT_EQ(cam.dequeue(fb, 0).code(), -EIO);
	EXPECT_EQ(cam.dequeue(fb, 0).code(), -EIO);
	EXPECT_EQ(cam.dequeue(fb, 0).code(), -ENODATA);
	EXPECT_EQ(cam.goodImages(), 1u);
	EXPECT_EQ(cam.badImages(), 2u);
	EXPECT_NE(cam.firstError().find("000001.png: not a regular file"), std::string::npos) << cam.firstError();
}

} // namespace
