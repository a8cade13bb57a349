// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <span>

#include "pirouette/common/status.h"
#include "pirouette/image/diagnostic.h"
#include "pirouette/image/mapping.h"

namespace pirouette::image {

// The system calls an install makes, behind an interface so tests can fail
// any single step (and tear a write in half) to prove that an interrupted
// install never leaves both slots unusable. Returns are as the syscalls'
// (fd / byte count / 0, or -errno).
class FileIo
{
public:
	virtual ~FileIo() = default;
	virtual int open(const char *path, int flags, mode_t mode) = 0;
	virtual ssize_t pwrite(int fd, const void *data, size_t size, off_t offset) = 0;
	virtual int fsync(int fd) = 0;
	virtual int close(int fd) = 0;
	virtual int rename(const char *from, const char *to) = 0;
	virtual int unlink(const char *path) = 0;
	virtual bool isBlockDevice(const char *path) = 0;
};
FileIo &systemFileIo();

// True if the two slot paths name the same file (same string, or the same
// device and inode, e.g. through a link): installImage refuses that.
bool sameSlotFile(const char *slotA, const char *slotB);

// Writes path atomically: a fresh temp file path.tmp-<random hex> created
// with O_EXCL | O_NOFOLLOW in path's directory (so a file or symlink planted
// at a predictable name is never followed or written), fsync, rename over
// path, fsync of the directory. On failure the temp file is removed and path is untouched.
Status writeFileAtomic(const char *path, std::span<const uint8_t> bytes, FileIo &io = systemFileIo(),
		       Diagnostic *why = nullptr);

// Full validation of one slot's bytes (image + schema). Sets *createdUnixSeconds.
struct SlotValidator {
	Status (*validate)(std::span<const uint8_t> bytes, bool blockDevice, void *ctx, uint64_t *createdUnixSeconds,
			   Diagnostic *why) = nullptr;
	void *ctx = nullptr;
};

struct SlotState {
	bool present = false; // the path could be opened and is not empty
	bool valid = false;
	uint64_t createdUnixSeconds = 0;
	Diagnostic why; // why it was refused (if !valid)
};

struct SlotReport {
	int active = -1; // 0 = A, 1 = B, -1 = none usable
	SlotState slot[2];
	char reason[2 * Diagnostic::kCapacity + 64] = {}; // one line: which slot and why
};

// Maps and validates both slots and keeps the mapping of the newest valid one
// (ties go to A). Fails only when neither slot is usable.
Status selectSlot(const char *slotA, const char *slotB, const SlotValidator &validator, SlotReport &report,
		  Mapping &chosen);

// Writes image into the inactive slot (the one selectSlot would not use;
// A when neither is valid), without touching the active one. Files: temp +
// fsync + rename. Block devices: header zeroed first, body, fsync, header
// last, fsync; a torn write therefore leaves an image with a bad magic or a
// bad checksum, which selectSlot rejects. The new image is validated before
// and read back after writing; one that is not newer than the active image
// is refused (it would never be chosen). *installedSlot gets 0 or 1.
Status installImage(std::span<const uint8_t> image, const char *slotA, const char *slotB,
		    const SlotValidator &validator, int *installedSlot = nullptr, FileIo &io = systemFileIo(),
		    Diagnostic *why = nullptr);

} // namespace pirouette::image
