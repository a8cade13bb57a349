// SPDX-License-Identifier: Apache-2.0
#include "pirouette/image/mapping.h"

#include <fcntl.h>
#include <linux/fs.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstdint>
#include <cstring>

#include "pirouette/image/format.h"

namespace pirouette::image {

Mapping::~Mapping() { close(); }

Mapping::Mapping(Mapping &&other) noexcept : addr_(other.addr_), size_(other.size_), blockDevice_(other.blockDevice_)
{
	other.addr_ = nullptr;
	other.size_ = 0;
}

Mapping &Mapping::operator=(Mapping &&other) noexcept
{
	if (this != &other) {
		close();
		addr_ = other.addr_;
		size_ = other.size_;
		blockDevice_ = other.blockDevice_;
		other.addr_ = nullptr;
		other.size_ = 0;
	}
	return *this;
}

void Mapping::close()
{
	if (addr_)
		munmap(addr_, size_);
	addr_ = nullptr;
	size_ = 0;
	blockDevice_ = false;
}

Status Mapping::open(const char *path, Diagnostic *why)
{
	close();
	int fd = ::open(path, O_RDONLY | O_CLOEXEC);
	if (fd < 0) {
		int e = errno;
		return fail(why, Status::error(-e, "cannot open image"), "%s: cannot open: %s", path, strerror(e));
	}
	struct stat st;
	if (fstat(fd, &st) != 0) {
		int e = errno;
		::close(fd);
		return fail(why, Status::error(-e, "cannot stat image"), "%s: cannot stat: %s", path, strerror(e));
	}
	uint64_t size = 0;
	bool block = false;
	if (S_ISREG(st.st_mode)) {
		size = uint64_t(st.st_size);
	} else if (S_ISBLK(st.st_mode)) {
		// A flash partition: map it whole; the header says how much of it is image.
		if (ioctl(fd, BLKGETSIZE64, &size) != 0) {
			int e = errno;
			::close(fd);
			return fail(why, Status::error(-e, "cannot size block device"), "%s: BLKGETSIZE64: %s", path,
				    strerror(e));
		}
		block = true;
	} else {
		::close(fd);
		return fail(why, Status::error(-EINVAL, "not a file or block device"),
			    "%s: neither a regular file nor a block device", path);
	}
	if (size == 0) {
		::close(fd);
		return fail(why, Status::error(-ENODATA, "empty slot"), "%s: empty (0 bytes)", path);
	}
	// A partition may be larger than any image: map only what an image can use.
	if (block && size > kMaxImageSize)
		size = kMaxImageSize;
	// 32-bit boards: the mapping length must fit size_t with room to spare.
	if (size > kMaxImageSize || size > SIZE_MAX / 2) {
		::close(fd);
		return fail(why, Status::error(-EFBIG, "image too large"), "%s: %" PRIu64 " bytes is too large", path,
			    size);
	}
	void *addr = mmap(nullptr, size_t(size), PROT_READ, MAP_PRIVATE, fd, 0);
	int e = errno;
	::close(fd); // the mapping keeps the file referenced
	if (addr == MAP_FAILED)
		return fail(why, Status::error(-e, "cannot map image"), "%s: mmap: %s", path, strerror(e));
	addr_ = addr;
	size_ = size_t(size);
	blockDevice_ = block;
	return Status::ok();
}

} // namespace pirouette::image
