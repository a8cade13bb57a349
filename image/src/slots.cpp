// SPDX-License-Identifier: Apache-2.0
#include "pirouette/image/slots.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <climits>
#include <cstdio>
#include <cstring>

#include <sodium.h>

#include "pirouette/image/format.h"

namespace pirouette::image {
namespace {

constexpr size_t kWriteChunk = 64 * 1024;

class SystemFileIo : public FileIo
{
public:
	int open(const char *path, int flags, mode_t mode) override
	{
		int fd = ::open(path, flags | O_CLOEXEC, mode);
		return fd < 0 ? -errno : fd;
	}
	ssize_t pwrite(int fd, const void *data, size_t size, off_t offset) override
	{
		ssize_t n = ::pwrite(fd, data, size, offset);
		return n < 0 ? -errno : n;
	}
	int fsync(int fd) override { return ::fsync(fd) ? -errno : 0; }
	int close(int fd) override { return ::close(fd) ? -errno : 0; }
	int rename(const char *from, const char *to) override { return ::rename(from, to) ? -errno : 0; }
	int unlink(const char *path) override { return ::unlink(path) ? -errno : 0; }
	bool isBlockDevice(const char *path) override
	{
		struct stat st;
		return ::stat(path, &st) == 0 && S_ISBLK(st.st_mode);
	}
};

// Writes all of data at offset, continuing after short writes.
int writeAll(FileIo &io, int fd, const uint8_t *data, size_t size, off_t offset)
{
	while (size) {
		ssize_t n = io.pwrite(fd, data, size < kWriteChunk ? size : kWriteChunk, offset);
		if (n < 0)
			return int(n);
		if (n == 0)
			return -EIO;
		data += n;
		size -= size_t(n);
		offset += n;
	}
	return 0;
}

const char *slotName(int i) { return i == 0 ? "A" : "B"; }

} // namespace

bool sameSlotFile(const char *slotA, const char *slotB)
{
	if (!slotA || !slotB || !*slotA || !*slotB)
		return false;
	if (!strcmp(slotA, slotB))
		return true;
	struct stat a, b;
	return ::stat(slotA, &a) == 0 && ::stat(slotB, &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

FileIo &systemFileIo()
{
	static SystemFileIo io;
	return io;
}

Status writeFileAtomic(const char *path, std::span<const uint8_t> bytes, FileIo &io, Diagnostic *why)
{
	char tmp[PATH_MAX];
	char dir[PATH_MAX];
	if (snprintf(tmp, sizeof(tmp), "%s.tmp-XXXXXXXXXXXXXXXX", path) >= int(sizeof(tmp)))
		return fail(why, Status::error(-ENAMETOOLONG, "path too long"), "%s: path too long", path);
	snprintf(dir, sizeof(dir), "%s", path);
	char *slash = strrchr(dir, '/');
	if (!slash)
		snprintf(dir, sizeof(dir), ".");
	else if (slash == dir)
		dir[1] = '\0';
	else
		*slash = '\0';

	// An unpredictable name next to the target, created exclusively and
	// never through a symlink: a file or link planted there beforehand makes
	// open fail (EEXIST) and another name is tried, it is never written.
	if (sodium_init() < 0)
		return fail(why, Status::error(-EIO, "no random source"), "%s: no random source for a temp name", path);
	int fd = -EEXIST;
	for (int attempt = 0; attempt < 16 && fd == -EEXIST; ++attempt) {
		uint64_t r = 0;
		randombytes_buf(&r, sizeof(r));
		snprintf(tmp, sizeof(tmp), "%s.tmp-%016" PRIx64, path, r);
		fd = io.open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW, 0644);
	}
	if (fd < 0)
		return fail(why, Status::error(fd, "cannot create temp file"), "%s: cannot create: %s", tmp,
			    strerror(-fd));
	int r = writeAll(io, fd, bytes.data(), bytes.size(), 0);
	const char *step = "write";
	if (!r) {
		r = io.fsync(fd);
		step = "fsync";
	}
	int rc = io.close(fd);
	if (!r && rc) {
		r = rc;
		step = "close";
	}
	if (!r) {
		r = io.rename(tmp, path);
		step = "rename";
	}
	if (r) {
		io.unlink(tmp);
		return fail(why, Status::error(r, "atomic write failed"), "%s: %s failed: %s (target untouched)", tmp,
			    step, strerror(-r));
	}
	// The rename is only durable once the directory entry is on disk.
	int dfd = io.open(dir, O_RDONLY | O_DIRECTORY, 0);
	if (dfd < 0)
		return fail(why, Status::error(dfd, "cannot open directory"), "%s: cannot open to fsync: %s", dir,
			    strerror(-dfd));
	r = io.fsync(dfd);
	io.close(dfd);
	if (r)
		return fail(why, Status::error(r, "directory fsync failed"), "%s: fsync: %s", dir, strerror(-r));
	return Status::ok();
}

Status selectSlot(const char *slotA, const char *slotB, const SlotValidator &validator, SlotReport &report,
		  Mapping &chosen)
{
	report = SlotReport();
	chosen.close();
	const char *paths[2] = { slotA, slotB };
	Mapping maps[2];
	for (int i = 0; i < 2; ++i) {
		SlotState &st = report.slot[i];
		if (!paths[i] || !*paths[i]) {
			(void)st.why.fail(Status::error(-ENOENT, "no slot"), "slot %s not configured", slotName(i));
			continue;
		}
		Status s = maps[i].open(paths[i], &st.why);
		if (!s)
			continue;
		st.present = true;
		s = validator.validate(maps[i].bytes(), maps[i].isBlockDevice(), validator.ctx, &st.createdUnixSeconds,
				       &st.why);
		st.valid = s.isOk();
		if (!st.valid)
			maps[i].close();
	}

	int pick = -1;
	if (report.slot[0].valid && report.slot[1].valid)
		pick = report.slot[1].createdUnixSeconds > report.slot[0].createdUnixSeconds ? 1 : 0;
	else if (report.slot[0].valid)
		pick = 0;
	else if (report.slot[1].valid)
		pick = 1;
	report.active = pick;

	if (pick < 0) {
		snprintf(report.reason, sizeof(report.reason), "no usable slot: A: %s; B: %s",
			 report.slot[0].why.message(), report.slot[1].why.message());
		return Status::error(-ENOENT, "no usable model image in either slot");
	}
	const int other = 1 - pick;
	if (report.slot[other].valid && report.slot[other].createdUnixSeconds == report.slot[pick].createdUnixSeconds)
		snprintf(report.reason, sizeof(report.reason),
			 "slot A: both slots valid and created at %" PRIu64 " (tie goes to A)",
			 report.slot[pick].createdUnixSeconds);
	else if (report.slot[other].valid)
		snprintf(report.reason, sizeof(report.reason),
			 "slot %s: newest valid image (created %" PRIu64 "; slot %s created %" PRIu64 ")",
			 slotName(pick), report.slot[pick].createdUnixSeconds, slotName(other),
			 report.slot[other].createdUnixSeconds);
	else
		snprintf(report.reason, sizeof(report.reason),
			 "slot %s: the only valid image (created %" PRIu64 "); slot %s refused: %s", slotName(pick),
			 report.slot[pick].createdUnixSeconds, slotName(other), report.slot[other].why.message());
	chosen = std::move(maps[pick]);
	return Status::ok();
}

Status installImage(std::span<const uint8_t> image, const char *slotA, const char *slotB,
		    const SlotValidator &validator, int *installedSlot, FileIo &io, Diagnostic *why)
{
	if (sameSlotFile(slotA, slotB))
		return fail(why, Status::error(-EINVAL, "both slots name one file"),
			    "--slot-a %s and --slot-b %s are the same file: an install would overwrite the active "
			    "image; nothing written",
			    slotA, slotB);
	uint64_t created = 0;
	Diagnostic own;
	Status s = validator.validate(image, false, validator.ctx, &created, &own);
	if (!s)
		return fail(why, s, "new image refused, nothing written: %s", own.message());

	int target = 0;
	{
		SlotReport report;
		Mapping active;
		if (selectSlot(slotA, slotB, validator, report, active)) {
			target = 1 - report.active;
			// Newest wins at boot: an image that is not newer would be
			// written and then never used.
			const uint64_t activeCreated = report.slot[report.active].createdUnixSeconds;
			if (created <= activeCreated)
				return fail(why, Status::error(-EEXIST, "image not newer than the active one"),
					    "new image (created %" PRIu64
					    ") is not newer than slot %s (created %" PRIu64
					    "), so it would never be used; nothing written",
					    created, slotName(report.active), activeCreated);
		}
	}
	const char *path = target == 0 ? slotA : slotB;
	if (!path || !*path)
		return fail(why, Status::error(-ENOENT, "no slot"), "inactive slot %s is not configured",
			    slotName(target));

	if (!io.isBlockDevice(path)) {
		s = writeFileAtomic(path, image, io, &own);
		if (!s)
			return fail(why, s, "slot %s: %s", slotName(target), own.message());
	} else {
		// A partition cannot be renamed over: invalidate its header first so
		// a reader never sees old header + new body, write the body, and
		// commit by writing the header last.
		if (image.size() < kHeaderSize)
			return fail(why, Status::error(-EINVAL, "image too short"), "image too short");
		int fd = io.open(path, O_WRONLY, 0);
		if (fd < 0)
			return fail(why, Status::error(fd, "cannot open slot"), "slot %s (%s): open: %s",
				    slotName(target), path, strerror(-fd));
		static const uint8_t zeros[kHeaderSize] = {};
		const char *step = "invalidate header";
		int r = writeAll(io, fd, zeros, kHeaderSize, 0);
		if (!r && !(r = io.fsync(fd)))
			step = "write body";
		if (!r && !(r = writeAll(io, fd, image.data() + kHeaderSize, image.size() - kHeaderSize, kHeaderSize)))
			step = "fsync body";
		if (!r && !(r = io.fsync(fd)))
			step = "write header";
		if (!r && !(r = writeAll(io, fd, image.data(), kHeaderSize, 0)))
			step = "fsync header";
		if (!r)
			r = io.fsync(fd);
		int rc = io.close(fd);
		if (!r && rc) {
			r = rc;
			step = "close";
		}
		if (r)
			return fail(why, Status::error(r, "slot write failed"), "slot %s (%s): %s failed: %s",
				    slotName(target), path, step, strerror(-r));
	}

	// Read back through a fresh mapping: what a reader will see.
	Mapping check;
	s = check.open(path, &own);
	if (s) {
		own.clear();
		uint64_t c2 = 0;
		s = validator.validate(check.bytes(), check.isBlockDevice() || io.isBlockDevice(path), validator.ctx,
				       &c2, &own);
		if (s && (check.bytes().size() < image.size() ||
			  memcmp(check.bytes().data(), image.data(), image.size()) != 0))
			s = own.fail(Status::error(-EIO, "read-back mismatch"),
				     "read-back differs from the image written");
	}
	if (!s)
		return fail(why, s, "slot %s (%s): read-back failed: %s", slotName(target), path, own.message());
	if (installedSlot)
		*installedSlot = target;
	return Status::ok();
}

} // namespace pirouette::image
