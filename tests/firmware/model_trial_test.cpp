// SPDX-License-Identifier: Apache-2.0
// Safe model updates on the A/B slots (roots/model_trial.h), runFirmware()
// on the simulated rig: a corrupt newest slot at boot runs the other slot and
// the status says "fallback"; a slot installed on trial is confirmed after
// tracker.trial_frames good frame sets; a clean stop before that keeps it on
// trial; a trial run that never confirmed (crash, watchdog) makes the next
// start reject the slot and run the other one; the next install then writes
// the rejected slot, not the good one; a slot that verifies but that the
// tracking pipeline refuses at start is rejected and the other slot runs in
// the same start.
#include "roots/model_trial.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pirouette/image/buffer.h"
#include "pirouette/image/slots.h"
#include "pirouette/model/model.h"

#include "../hal/sim/sim_test_util.h"
#include "config.h"
#include "roots/board.h"

using namespace pirouette;

namespace {

class Trial : public ::testing::Test
{
protected:
	void SetUp() override
	{
		dir_ = testing::TempDir() + "/fwtrial_" + std::to_string(::getpid()) + "_" +
		       ::testing::UnitTest::GetInstance()->current_test_info()->name();
		ASSERT_EQ(::mkdir(dir_.c_str(), 0755), 0) << dir_;
		a_ = dir_ + "/model.a";
		b_ = dir_ + "/model.b";
	}
	void TearDown() override
	{
		for (const std::string &p :
		     { a_, b_, a_ + ".trial", b_ + ".trial", a_ + ".rejected", b_ + ".rejected", dir_ + "/new.pmdl" })
			::unlink(p.c_str());
		::rmdir(dir_.c_str());
	}
	// blobs: keep this many of the example's appearance blobs (0: all).
	static bool write(const std::string &path, uint64_t created, size_t blobs = 0)
	{
		model::WriteOptions o;
		o.createdUnixSeconds = created;
		model::ModelData m = model::exampleModel();
		if (blobs)
			m.blobs.resize(blobs);
		image::Diagnostic why;
		return model::writeModelImage(m, path, o, &why).isOk();
	}
	// What `pirouette model install` does: the inactive slot, then the trial mark.
	int install(uint64_t created, size_t blobs = 0)
	{
		const std::string img = dir_ + "/new.pmdl";
		if (!write(img, created, blobs))
			return -1;
		std::ifstream in(img, std::ios::binary);
		// An ImageBuffer, as `pirouette model install` reads it: a plain
		// vector is only 8-byte aligned on armhf, and the image needs 16.
		const std::vector<char> raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
		image::ImageBuffer bytes(raw.begin(), raw.end());
		int slot = -1;
		image::Diagnostic why;
		if (!image::installImage(bytes, a_.c_str(), b_.c_str(), model::slotValidator({}), &slot,
					 image::systemFileIo(), &why)) {
			ADD_FAILURE() << "install: " << why.message();
			return -1;
		}
		std::string err;
		if (!firmware::writeTrialMark(slot == 0 ? a_ : b_, firmware::TrialMark::Installed, &err)) {
			ADD_FAILURE() << "trial mark: " << err;
			return -1;
		}
		return slot;
	}
	bool run(uint64_t frames, uint32_t trialFrames, firmware::RunReport &rep, std::string &err)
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
		cfg.tracker.slotA = a_;
		cfg.tracker.slotB = b_;
		cfg.tracker.particles = 20;
		cfg.tracker.trialFrames = trialFrames;
		firmware::RunOptions opts;
		opts.frames = frames;
		records_.clear();
		opts.onStatus = [this](const hal::StatusRecord &r) {
			records_.push_back(r);
		};
		return firmware::runFirmware(cfg, rig, opts, io, rep, &err);
	}
	static bool exists(const std::string &p)
	{
		struct stat st;
		return ::stat(p.c_str(), &st) == 0;
	}
	std::string dir_, a_, b_;
	std::vector<hal::StatusRecord> records_;
};

TEST_F(Trial, CorruptActiveSlotAtBootRunsOnTheOtherAndTheStatusSaysSo)
{
	ASSERT_TRUE(write(a_, 1000));
	ASSERT_TRUE(write(b_, 2000)); // newer: the active slot
	{
		// Flip one byte in the middle of B's body (a bad sector, a torn copy).
		FILE *f = std::fopen(b_.c_str(), "r+b");
		ASSERT_NE(f, nullptr);
		std::fseek(f, 0, SEEK_END);
		const long n = std::ftell(f);
		std::fseek(f, n / 2, SEEK_SET);
		const int c = std::fgetc(f);
		std::fseek(f, n / 2, SEEK_SET);
		std::fputc(c ^ 0x5a, f);
		std::fclose(f);
	}
	firmware::RunReport rep;
	std::string err;
	ASSERT_TRUE(run(3, 300, rep, err)) << err;
	EXPECT_EQ(rep.slotLetter, 'A');
	EXPECT_EQ(rep.frames, 3u);
	EXPECT_EQ(rep.modelState, 2) << "fallback";
	ASSERT_FALSE(rep.modelNotes.empty());
	EXPECT_NE(rep.modelNotes[0].find("slot B refused"), std::string::npos) << rep.modelNotes[0];
	EXPECT_NE(firmware::formatReport(rep).find("model: slot B refused"), std::string::npos);
	ASSERT_FALSE(records_.empty());
	EXPECT_EQ(records_.back().modelSlot, 'A');
	EXPECT_EQ(records_.back().modelState, 2);
	char json[2048];
	ASSERT_GT(hal::formatStatusJson(records_.back(), "box", json, sizeof(json)), 0);
	EXPECT_NE(std::string(json).find("\"slot\":\"A\""), std::string::npos) << json;
	EXPECT_NE(std::string(json).find("\"state\":\"fallback\""), std::string::npos) << json;
}

TEST_F(Trial, InstalledSlotIsConfirmedAfterNGoodFramesAndStaysOnTrialAfterACleanEarlyStop)
{
	ASSERT_TRUE(write(a_, 1000));
	ASSERT_EQ(install(2000), 1) << "the inactive slot is B";
	EXPECT_EQ(firmware::readTrialMark(b_), firmware::TrialMark::Installed);

	// A clean stop before trial_frames: still on trial, marked "installed" again.
	firmware::RunReport rep;
	std::string err;
	ASSERT_TRUE(run(3, 8, rep, err)) << err;
	EXPECT_EQ(rep.slotLetter, 'B');
	EXPECT_EQ(rep.modelState, 1) << "trial";
	EXPECT_FALSE(rep.trialConfirmed);
	ASSERT_FALSE(records_.empty());
	EXPECT_EQ(records_.front().modelState, 1);
	EXPECT_EQ(firmware::readTrialMark(b_), firmware::TrialMark::Installed);

	// Enough good frames: confirmed, the mark is gone.
	firmware::RunReport rep2;
	ASSERT_TRUE(run(12, 8, rep2, err)) << err;
	EXPECT_EQ(rep2.slotLetter, 'B');
	EXPECT_TRUE(rep2.trialConfirmed);
	EXPECT_EQ(rep2.modelState, 0);
	EXPECT_EQ(firmware::readTrialMark(b_), firmware::TrialMark::None);
	EXPECT_NE(firmware::formatReport(rep2).find("model: trial confirmed"), std::string::npos);
}

TEST_F(Trial, TrialRunThatNeverConfirmedIsRejectedAtTheNextStart)
{
	ASSERT_TRUE(write(a_, 1000));
	ASSERT_EQ(install(2000), 1);
	// What a trial run that crashed, hung (watchdog) or was refused leaves.
	std::string err;
	ASSERT_TRUE(firmware::writeTrialMark(b_, firmware::TrialMark::Started, &err)) << err;

	firmware::RunReport rep;
	ASSERT_TRUE(run(3, 300, rep, err)) << err;
	EXPECT_EQ(rep.slotLetter, 'A') << "runs on the other slot";
	EXPECT_EQ(rep.modelState, 2);
	ASSERT_FALSE(rep.modelNotes.empty());
	EXPECT_NE(rep.modelNotes[0].find("never confirmed"), std::string::npos) << rep.modelNotes[0];
	EXPECT_FALSE(exists(b_)) << "moved aside";
	EXPECT_TRUE(exists(b_ + ".rejected"));
	EXPECT_EQ(firmware::readTrialMark(b_), firmware::TrialMark::None);
	ASSERT_FALSE(records_.empty());
	EXPECT_EQ(records_.back().modelState, 2);

	// The next install goes into the rejected slot, never over the good one.
	EXPECT_EQ(install(3000), 1);
	firmware::RunReport rep2;
	ASSERT_TRUE(run(3, 300, rep2, err)) << err;
	EXPECT_EQ(rep2.slotLetter, 'B');
	EXPECT_EQ(rep2.modelState, 1);
}

TEST_F(Trial, SlotThatVerifiesButIsRefusedAtStartIsRejectedAndTheOtherSlotRuns)
{
	ASSERT_TRUE(write(a_, 1000));
	// One appearance blob: the image verifies (the loader takes 1..kMaxBlobs
	// blobs) but the pipeline's visitor calibration needs two anchors, so
	// the start refuses it.
	ASSERT_EQ(install(2000, 1), 1);
	{
		image::SlotReport sr;
		model::LoadedModel m;
		ASSERT_TRUE(model::loadModelFromSlots(a_.c_str(), b_.c_str(), {}, m, &sr).isOk()) << sr.reason;
		ASSERT_EQ(sr.active, 1) << "B verifies and is the newer: the slot the start picks";
	}

	firmware::RunReport rep;
	std::string err;
	ASSERT_TRUE(run(3, 300, rep, err)) << err;
	EXPECT_EQ(rep.slotLetter, 'A') << "started from the other slot";
	EXPECT_EQ(rep.frames, 3u);
	EXPECT_EQ(rep.modelState, 2) << "fallback";
	EXPECT_NE(rep.modelSlot.find("fallback: slot B was refused at start"), std::string::npos) << rep.modelSlot;
	ASSERT_FALSE(rep.modelNotes.empty());
	EXPECT_NE(rep.modelNotes.back().find("slot B refused at start"), std::string::npos) << rep.modelNotes.back();
	EXPECT_NE(rep.modelNotes.back().find("anchor count"), std::string::npos) << rep.modelNotes.back();
	EXPECT_NE(firmware::formatReport(rep).find("model: slot B refused at start"), std::string::npos);
	EXPECT_FALSE(exists(b_)) << "on trial: moved aside";
	EXPECT_TRUE(exists(b_ + ".rejected"));
	EXPECT_EQ(firmware::readTrialMark(b_), firmware::TrialMark::None);
	ASSERT_FALSE(records_.empty());
	EXPECT_EQ(records_.back().modelSlot, 'A');
	EXPECT_EQ(records_.back().modelState, 2);
	char json[hal::kStatusJsonMax];
	ASSERT_GT(hal::formatStatusJson(records_.back(), "box", json, sizeof(json)), 0);
	EXPECT_NE(std::string(json).find("\"slot\":\"A\""), std::string::npos) << json;
	EXPECT_NE(std::string(json).find("\"state\":\"fallback\""), std::string::npos) << json;

	// Both slots refused: the run ends with a reason naming both.
	ASSERT_TRUE(write(a_, 3000, 1));
	ASSERT_TRUE(write(b_, 1000));
	{
		FILE *f = std::fopen(b_.c_str(), "r+b");
		ASSERT_NE(f, nullptr);
		std::fseek(f, 100, SEEK_SET);
		const int c = std::fgetc(f);
		std::fseek(f, 100, SEEK_SET);
		std::fputc(c ^ 0x5a, f);
		std::fclose(f);
	}
	firmware::RunReport rep2;
	EXPECT_FALSE(run(3, 300, rep2, err));
	EXPECT_NE(err.find("anchor count"), std::string::npos) << err;
	EXPECT_NE(err.find("slot B is not usable"), std::string::npos) << err;
}

} // namespace
