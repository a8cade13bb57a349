// SPDX-License-Identifier: Apache-2.0
#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/image/image.h"
#include "pirouette/image/slots.h"

#include "model_fixture.h"

using namespace pirouette;
using namespace pirouette::model;

namespace {

image::ImageBuffer imageCreatedAt(uint64_t t, const uint8_t *sk = nullptr, int M = 4)
{
	WriteOptions o = fixture::fixedOptions();
	o.createdUnixSeconds = t;
	o.secretKey = sk;
	image::ImageBuffer img;
	EXPECT_TRUE(encodeModelImage(fixture::smallModel(M), o, img));
	return img;
}

void writeFile(const std::string &path, const image::ImageBuffer &bytes)
{
	std::ofstream f(path, std::ios::binary | std::ios::trunc);
	f.write(reinterpret_cast<const char *>(bytes.data()), std::streamsize(bytes.size()));
}

class Slots : public ::testing::Test
{
protected:
	void SetUp() override
	{
		char tmpl[] = "/tmp/pirouette_slots_XXXXXX";
		ASSERT_TRUE(mkdtemp(tmpl));
		dir_ = tmpl;
		a_ = dir_ + "/slot_a";
		b_ = dir_ + "/slot_b";
	}
	void TearDown() override
	{
		for (const std::string &p : { a_, b_, a_ + ".tmp", b_ + ".tmp" })
			unlink(p.c_str());
		rmdir(dir_.c_str());
	}
	int load(const LoadOptions &o = {}, image::SlotReport *rep = nullptr)
	{
		LoadedModel lm;
		image::SlotReport local;
		image::SlotReport &r = rep ? *rep : local;
		if (!loadModelFromSlots(a_.c_str(), b_.c_str(), o, lm, &r))
			return -1;
		EXPECT_TRUE(lm.isLoaded());
		return r.active;
	}
	uint64_t createdOfActive()
	{
		LoadedModel lm;
		if (!loadModelFromSlots(a_.c_str(), b_.c_str(), {}, lm))
			return 0;
		return lm.view().info().createdUnixSeconds;
	}
	std::string dir_, a_, b_;
};

} // namespace

TEST_F(Slots, NewestValidWins)
{
	writeFile(a_, imageCreatedAt(100));
	writeFile(b_, imageCreatedAt(200));
	image::SlotReport r;
	EXPECT_EQ(load({}, &r), 1);
	EXPECT_NE(std::string(r.reason).find("newest"), std::string::npos) << r.reason;
	writeFile(a_, imageCreatedAt(300));
	EXPECT_EQ(load(), 0);
}

TEST_F(Slots, FallsBackWhenEitherSlotIsCorruptOrEmpty)
{
	for (int bad = 0; bad < 2; ++bad) {
		const std::string &badPath = bad ? b_ : a_;
		const std::string &goodPath = bad ? a_ : b_;
		image::ImageBuffer newer = imageCreatedAt(200), older = imageCreatedAt(100);
		newer[newer.size() / 2] ^= 4; // corrupt the newer image
		writeFile(badPath, newer);
		writeFile(goodPath, older);
		image::SlotReport r;
		EXPECT_EQ(load({}, &r), 1 - bad);
		EXPECT_NE(std::string(r.reason).find("refused"), std::string::npos) << r.reason;
		EXPECT_FALSE(r.slot[bad].valid);
		EXPECT_TRUE(r.slot[bad].present);

		writeFile(badPath, {}); // empty
		EXPECT_EQ(load({}, &r), 1 - bad);
		EXPECT_NE(std::string(r.slot[bad].why.message()).find("empty"), std::string::npos);
		unlink(badPath.c_str()); // missing
		EXPECT_EQ(load({}, &r), 1 - bad);
		image::ImageBuffer erased(4096, 0xff); // erased flash
		writeFile(badPath, erased);
		EXPECT_EQ(load({}, &r), 1 - bad);
		EXPECT_NE(std::string(r.slot[bad].why.message()).find("erased"), std::string::npos);
	}
}

TEST_F(Slots, NeitherUsable)
{
	writeFile(a_, { 1, 2, 3 });
	image::SlotReport r;
	EXPECT_EQ(load({}, &r), -1);
	EXPECT_NE(std::string(r.reason).find("no usable slot"), std::string::npos);
}

TEST_F(Slots, PublicKeyRefusesUnsignedSlot)
{
	uint8_t pk[32], sk[64];
	image::generateKeyPair(pk, sk);
	writeFile(a_, imageCreatedAt(100, sk));
	writeFile(b_, imageCreatedAt(200)); // newer but unsigned
	LoadOptions o;
	o.publicKey = pk;
	image::SlotReport r;
	EXPECT_EQ(load(o, &r), 0);
	EXPECT_NE(std::string(r.slot[1].why.message()).find("unsigned"), std::string::npos);
	EXPECT_EQ(load(), 1); // without a key the newer one is used
}

namespace {

// Real file I/O that fails at call number failAt (counting every call);
// a failing pwrite first writes half of its bytes (a torn write).
class FaultyIo : public image::FileIo
{
public:
	FaultyIo(int failAt, bool blockMode) : failAt_(failAt), block_(blockMode) {}
	int calls = 0;
	bool failed = false;

	int open(const char *path, int flags, mode_t mode) override
	{
		if (hit())
			return -EIO;
		int fd = ::open(path, flags, mode);
		return fd < 0 ? -errno : fd;
	}
	ssize_t pwrite(int fd, const void *data, size_t size, off_t off) override
	{
		if (hit()) {
			(void)!::pwrite(fd, data, size / 2, off);
			return -EIO;
		}
		// Small steps, so "every write step" means many steps.
		ssize_t n = ::pwrite(fd, data, size < 512 ? size : 512, off);
		return n < 0 ? -errno : n;
	}
	int fsync(int fd) override { return hit() ? -EIO : (::fsync(fd) ? -errno : 0); }
	int close(int fd) override
	{
		::close(fd);
		return hit() ? -EIO : 0;
	}
	int rename(const char *from, const char *to) override
	{
		return hit() ? -EIO : (::rename(from, to) ? -errno : 0);
	}
	int unlink(const char *path) override { return ::unlink(path) ? -errno : 0; }
	bool isBlockDevice(const char *) override { return block_; }

private:
	bool hit()
	{
		if (calls++ == failAt_) {
			failed = true;
			return true;
		}
		return false;
	}
	int failAt_;
	bool block_;
};

} // namespace

TEST_F(Slots, InterruptedInstallAtEveryStepLeavesAUsableSlot)
{
	LoadOptions opts;
	opts.allowTrailingBytes = true; // block mode on a regular file leaves old bytes beyond the image
	const image::SlotValidator validator = slotValidator(opts);
	for (bool block : { false, true }) {
		// A holds the running image; B an older one; the new one is larger
		// (M = 8) so every write step is a different prefix.
		const auto running = imageCreatedAt(200);
		const auto old = imageCreatedAt(100);
		const auto fresh = imageCreatedAt(300, nullptr, 8);
		int steps = 0;
		for (int failAt = 0;; ++failAt) {
			writeFile(a_, running);
			writeFile(b_, old);
			FaultyIo io(failAt, block);
			int slot = -1;
			image::Diagnostic why;
			Status s = image::installImage(fresh, a_.c_str(), b_.c_str(), validator, &slot, io, &why);
			LoadedModel lm;
			image::SlotReport r;
			ASSERT_TRUE(loadModelFromSlots(a_.c_str(), b_.c_str(), opts, lm, &r))
				<< "block=" << block << " failAt=" << failAt << ": " << r.reason;
			const uint64_t t = lm.view().info().createdUnixSeconds;
			// The running image is never touched; the result is it or the new one.
			EXPECT_TRUE(t == 200 || t == 300) << t;
			if (!io.failed) {
				ASSERT_TRUE(s) << why.message();
				EXPECT_EQ(slot, 1);
				EXPECT_EQ(t, 300u);
				steps = failAt;
				break;
			}
			EXPECT_FALSE(s.isOk() && t != 300) << "reported success but the new image is not active";
		}
		EXPECT_GT(steps, 10) << "block=" << block;
	}
}

TEST_F(Slots, InstallGoesToTheInactiveSlotAndRefusesBadImages)
{
	LoadOptions opts;
	const image::SlotValidator v = slotValidator(opts);
	int slot = -1;
	// Neither slot present: install goes to A.
	ASSERT_TRUE(image::installImage(imageCreatedAt(100), a_.c_str(), b_.c_str(), v, &slot));
	EXPECT_EQ(slot, 0);
	ASSERT_TRUE(image::installImage(imageCreatedAt(200), a_.c_str(), b_.c_str(), v, &slot));
	EXPECT_EQ(slot, 1);
	ASSERT_TRUE(image::installImage(imageCreatedAt(300), a_.c_str(), b_.c_str(), v, &slot));
	EXPECT_EQ(slot, 0); // A held the older one
	EXPECT_EQ(createdOfActive(), 300u);
	image::Diagnostic older;
	EXPECT_FALSE(image::installImage(imageCreatedAt(300), a_.c_str(), b_.c_str(), v, &slot, image::systemFileIo(),
					 &older));
	EXPECT_NE(std::string(older.message()).find("not newer"), std::string::npos) << older.message();
	auto bad = imageCreatedAt(400);
	bad[2000] ^= 1;
	image::Diagnostic why;
	EXPECT_FALSE(image::installImage(bad, a_.c_str(), b_.c_str(), v, &slot, image::systemFileIo(), &why));
	EXPECT_NE(std::string(why.message()).find("nothing written"), std::string::npos);
	EXPECT_EQ(createdOfActive(), 300u);
}

// The temp file of an atomic write has an unpredictable name, is created with
// O_EXCL | O_NOFOLLOW, so a symlink planted at the old fixed name (path.tmp)
// or anywhere else is never followed; both slots naming one file is refused.
TEST_F(Slots, TempFilesNeverFollowAPlantedSymlinkAndSlotsMustDiffer)
{
	const std::string victim = dir_ + "/victim";
	writeFile(victim, image::ImageBuffer{ 'k', 'e', 'e', 'p' });
	for (const std::string &p : { a_ + ".tmp", b_ + ".tmp" })
		ASSERT_EQ(symlink(victim.c_str(), p.c_str()), 0);
	LoadOptions opts;
	const image::SlotValidator v = slotValidator(opts);
	int slot = -1;
	image::Diagnostic why;
	ASSERT_TRUE(
		image::installImage(imageCreatedAt(100), a_.c_str(), b_.c_str(), v, &slot, image::systemFileIo(), &why))
		<< why.message();
	ASSERT_TRUE(image::writeFileAtomic(b_.c_str(), imageCreatedAt(50), image::systemFileIo(), &why))
		<< why.message();
	std::ifstream in(victim, std::ios::binary);
	std::string kept((std::istreambuf_iterator<char>(in)), {});
	EXPECT_EQ(kept, "keep");
	// No temp file left next to the slots.
	int left = 0;
	if (DIR *d = opendir(dir_.c_str())) {
		while (dirent *e = readdir(d))
			left += strstr(e->d_name, ".tmp-") != nullptr;
		closedir(d);
	}
	EXPECT_EQ(left, 0);
	for (const std::string &p : { a_ + ".tmp", b_ + ".tmp", victim })
		unlink(p.c_str());

	// An attacker who wins the race and plants a link at the chosen name
	// itself: O_EXCL | O_NOFOLLOW make the open fail and another name is used.
	struct RacingIo : image::FileIo {
		std::string target;
		int planted = 0;
		int open(const char *path, int flags, mode_t mode) override
		{
			if (strstr(path, ".tmp-") && planted++ == 0) {
				EXPECT_EQ(symlink(target.c_str(), path), 0);
			}
			return image::systemFileIo().open(path, flags, mode);
		}
		ssize_t pwrite(int fd, const void *d, size_t n, off_t o) override
		{
			return image::systemFileIo().pwrite(fd, d, n, o);
		}
		int fsync(int fd) override { return image::systemFileIo().fsync(fd); }
		int close(int fd) override { return image::systemFileIo().close(fd); }
		int rename(const char *a, const char *b) override { return image::systemFileIo().rename(a, b); }
		int unlink(const char *p) override { return image::systemFileIo().unlink(p); }
		bool isBlockDevice(const char *p) override { return image::systemFileIo().isBlockDevice(p); }
	} racing;
	writeFile(victim, image::ImageBuffer{ 'k', 'e', 'e', 'p' });
	racing.target = victim;
	ASSERT_TRUE(image::writeFileAtomic(b_.c_str(), imageCreatedAt(60), racing, &why)) << why.message();
	EXPECT_EQ(racing.planted, 2); // the planted name was skipped, a second one used
	{
		std::ifstream again(victim, std::ios::binary);
		EXPECT_EQ(std::string((std::istreambuf_iterator<char>(again)), {}), "keep");
	}
	if (DIR *d = opendir(dir_.c_str())) {
		while (dirent *e = readdir(d))
			if (strstr(e->d_name, ".tmp-"))
				unlink((dir_ + "/" + e->d_name).c_str()); // the attacker's link
		closedir(d);
	}
	unlink(victim.c_str());

	// The same file twice, by name or through a link.
	image::Diagnostic same;
	EXPECT_FALSE(image::installImage(imageCreatedAt(300), a_.c_str(), a_.c_str(), v, &slot, image::systemFileIo(),
					 &same));
	EXPECT_NE(std::string(same.message()).find("are the same file"), std::string::npos) << same.message();
	const std::string link = dir_ + "/link_a";
	ASSERT_EQ(symlink(a_.c_str(), link.c_str()), 0);
	EXPECT_TRUE(image::sameSlotFile(a_.c_str(), link.c_str()));
	EXPECT_FALSE(image::sameSlotFile(a_.c_str(), b_.c_str()));
	EXPECT_FALSE(image::installImage(imageCreatedAt(300), a_.c_str(), link.c_str(), v, &slot, image::systemFileIo(),
					 &same));
	unlink(link.c_str());
}
