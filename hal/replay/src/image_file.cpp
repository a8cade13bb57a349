// SPDX-License-Identifier: Apache-2.0
#include "pirouette/replay/image_file.h"

#include <fcntl.h>
#include <spng.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>

namespace pirouette::replay {
namespace {

Status fail(std::string *error, const std::string &msg, int code = -EINVAL)
{
	if (error)
		*error = msg;
	return Status::error(code, "replay: bad image file");
}

uint32_t be32(const uint8_t *p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

} // namespace

bool parsePngHeader(const uint8_t *d, size_t n, PngInfo &out, std::string *error)
{
	static const uint8_t kSig[8] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n' };
	out = PngInfo{};
	if (n < 8 || memcmp(d, kSig, 8) != 0) {
		if (error)
			*error = "not a PNG file (no PNG signature)";
		return false;
	}
	if (n < 33 || be32(d + 8) != 13 || memcmp(d + 12, "IHDR", 4) != 0) {
		if (error)
			*error = "PNG without an IHDR chunk first";
		return false;
	}
	out.width = be32(d + 16);
	out.height = be32(d + 20);
	out.bitDepth = d[24];
	const int colourType = d[25];
	switch (colourType) {
	case 0:
		out.channels = 1;
		out.grey = true;
		break;
	case 2:
		out.channels = 3;
		break;
	case 3:
		out.channels = 1; // palette, decoded to colour
		break;
	case 4:
		out.channels = 2;
		out.grey = true;
		break;
	case 6:
		out.channels = 4;
		break;
	default:
		if (error)
			*error = "PNG colour type " + std::to_string(colourType) + " is not one of 0, 2, 3, 4, 6";
		return false;
	}
	return true;
}

Status readRegularFile(const std::string &path, size_t maxBytes, std::string &out, std::string *error)
{
	out.clear();
	// O_NONBLOCK: opening a FIFO without a writer returns at once instead of
	// waiting for one; fstat then refuses anything but a regular file.
	const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
	if (fd < 0)
		return fail(error, path + ": cannot open: " + strerror(errno), -errno);
	struct stat st;
	if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
		::close(fd);
		return fail(error, path + ": not a regular file (a FIFO, device or directory)");
	}
	if (uint64_t(st.st_size) > maxBytes) {
		::close(fd);
		return fail(error, path + ": " + std::to_string(st.st_size) + " bytes, more than the " +
					   std::to_string(maxBytes) + " expected at most");
	}
	out.resize(size_t(st.st_size));
	size_t got = 0;
	while (got < out.size()) {
		const ssize_t r = ::read(fd, out.data() + got, out.size() - got);
		if (r < 0 && errno == EINTR)
			continue;
		if (r <= 0)
			break;
		got += size_t(r);
	}
	::close(fd);
	out.resize(got);
	return Status::ok();
}

Status probePng(const std::string &path, PngInfo &info, std::string *error)
{
	std::string head;
	// The header is in the first 33 bytes; read a little of any size file.
	const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
	if (fd < 0)
		return fail(error, path + ": cannot open: " + strerror(errno), -errno);
	struct stat st;
	if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
		::close(fd);
		return fail(error, path + ": not a regular file (a FIFO, device or directory)");
	}
	uint8_t buf[33];
	const ssize_t n = ::pread(fd, buf, sizeof(buf), 0);
	::close(fd);
	std::string why;
	if (n < 0 || !parsePngHeader(buf, size_t(n), info, &why))
		return fail(error, path + ": " + (n < 0 ? std::string("read failed") : why));
	return Status::ok();
}

// ---- libspng with preallocated working memory ----

// libspng's allocator hooks carry no user pointer: the arena of the reader
// that is decoding is thread-local for the duration of one read().
struct PngReader::Arena {
	uint8_t *base = nullptr;
	size_t cap = 0, used = 0;
	uint64_t fallbacks = 0; // allocations that did not fit (served by malloc)
	bool contains(const void *p) const { return p >= base && p < base + cap; }
};

namespace {

thread_local PngReader::Arena *tArena = nullptr;

// Every block carries its size (for realloc) in a 16-byte header.
struct alignas(16) BlockHeader {
	size_t size;
};
static_assert(sizeof(BlockHeader) == 16, "16-byte header");

void *arenaMalloc(size_t n)
{
	PngReader::Arena *a = tArena;
	// Absurd sizes (over 1 TiB, or a quarter of the address space where
	// size_t is 32 bits, as on armhf) are refused before the rounding below
	// can wrap.
	if (uint64_t(n) > std::min<uint64_t>(uint64_t(1) << 40, std::numeric_limits<size_t>::max() / 4))
		return nullptr;
	const size_t need = ((n + 15) & ~size_t(15)) + sizeof(BlockHeader);
	if (a && a->cap - a->used >= need) {
		auto *h = reinterpret_cast<BlockHeader *>(a->base + a->used);
		a->used += need;
		h->size = n;
		return h + 1;
	}
	if (a)
		a->fallbacks++;
	auto *h = static_cast<BlockHeader *>(std::malloc(n + sizeof(BlockHeader)));
	if (!h)
		return nullptr;
	h->size = n;
	return h + 1;
}

void arenaFree(void *p)
{
	if (!p)
		return;
	if (tArena && tArena->contains(p))
		return; // released all at once when the read ends
	std::free(static_cast<BlockHeader *>(p) - 1);
}

void *arenaRealloc(void *p, size_t n)
{
	if (!p)
		return arenaMalloc(n);
	const size_t old = (static_cast<BlockHeader *>(p) - 1)->size;
	if (n <= old)
		return p;
	void *q = arenaMalloc(n);
	if (!q)
		return nullptr;
	memcpy(q, p, old);
	arenaFree(p);
	return q;
}

void *arenaCalloc(size_t count, size_t size)
{
	if (size && count > SIZE_MAX / size)
		return nullptr;
	void *p = arenaMalloc(count * size);
	if (p)
		memset(p, 0, count * size);
	return p;
}

spng_alloc kArenaAlloc = { arenaMalloc, arenaRealloc, arenaCalloc, arenaFree };

// The reader's arena is the current one for the scope; the next read starts empty.
struct ArenaScope {
	explicit ArenaScope(PngReader::Arena *a)
	{
		a->used = 0;
		tArena = a;
	}
	~ArenaScope() { tArena = nullptr; }
};

size_t maxFileBytes(int width, int height)
{
	// A PNG is at most its raw pixels (4 channels, 16 bit) plus chunk overhead.
	return size_t(width) * size_t(height) * 8 + (1u << 20);
}

} // namespace

PngReader::~PngReader()
{
	if (arena_) {
		::operator delete(arena_->base, std::align_val_t(64));
		delete arena_;
	}
}

Status PngReader::init(int width, int height)
{
	if (width < 1 || height < 1 || width > 16384 || height > 16384)
		return Status::error(-EINVAL, "png reader: size outside 1..16384");
	width_ = width;
	height_ = height;
	file_.assign(maxFileBytes(width, height), 0);
	if (!arena_)
		arena_ = new Arena;
	else
		::operator delete(arena_->base, std::align_val_t(64));
	// libspng's context, zlib's inflate state and 32 KiB window, and a few
	// scanline buffers (RGBA16 at most: 8 bytes a pixel): 256 KiB + 8 rows.
	arena_->cap = (size_t(256) << 10) + size_t(width) * 8 * 8;
	arena_->base = static_cast<uint8_t *>(::operator new(arena_->cap, std::align_val_t(64)));
	arena_->used = 0;
	arena_->fallbacks = 0;
	return Status::ok();
}

Status PngReader::read(const char *path, uint8_t *dst, size_t dstBytes, int &channels, std::string *error)
{
	channels = 0;
	if (!arena_)
		return fail(error, std::string(path) + ": png reader not initialised", -EINVAL);
	const size_t pixels = size_t(width_) * size_t(height_);
	if (dstBytes < pixels * 3)
		return fail(error, std::string(path) + ": destination smaller than width x height x 3", -EINVAL);
	// Regular files only, never blocking, at most maxFileBytes.
	const int fd = ::open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
	if (fd < 0) {
		const int e = errno;
		return fail(error, std::string(path) + ": cannot open: " + strerror(e), -e);
	}
	struct stat st;
	if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
		::close(fd);
		return fail(error, std::string(path) + ": not a regular file (a FIFO, device or directory)");
	}
	if (uint64_t(st.st_size) > file_.size()) {
		::close(fd);
		return fail(error, std::string(path) + ": " + std::to_string(st.st_size) + " bytes, more than the " +
					   std::to_string(file_.size()) + " expected at most");
	}
	size_t got = 0;
	const size_t want = size_t(st.st_size);
	while (got < want) {
		const ssize_t r = ::read(fd, file_.data() + got, want - got);
		if (r < 0 && errno == EINTR)
			continue;
		if (r <= 0)
			break;
		got += size_t(r);
	}
	::close(fd);
	PngInfo info;
	if (!parsePngHeader(file_.data(), got, info, error)) {
		if (error)
			*error = std::string(path) + ": " + *error;
		return Status::error(-EINVAL, "replay: bad image file");
	}
	if (info.width != uint32_t(width_) || info.height != uint32_t(height_))
		return fail(error, std::string(path) + ": PNG header says " + std::to_string(info.width) + "x" +
					   std::to_string(info.height) + ", the rig's camera is " +
					   std::to_string(width_) + "x" + std::to_string(height_));
	if (info.bitDepth != 8)
		return fail(error,
			    std::string(path) + ": " + std::to_string(info.bitDepth) + "-bit PNG, expected 8-bit");

	ArenaScope scope(arena_);
	spng_ctx *ctx = spng_ctx_new2(&kArenaAlloc, 0);
	if (!ctx)
		return fail(error, std::string(path) + ": cannot decode: out of decoder memory", -ENOMEM);
	// Colour type 0 decodes to grey directly; grey + alpha (4) via RGB.
	const bool grey = info.grey;
	const int fmt = info.grey && info.channels == 1 ? SPNG_FMT_G8 : SPNG_FMT_RGB8;
	size_t len = 0;
	int rc = spng_set_image_limits(ctx, uint32_t(width_), uint32_t(height_));
	if (!rc)
		rc = spng_set_chunk_limits(ctx, got, got);
	if (!rc)
		rc = spng_set_png_buffer(ctx, file_.data(), got);
	if (!rc)
		rc = spng_decoded_image_size(ctx, fmt, &len);
	if (!rc && len > dstBytes)
		rc = SPNG_EBUFSIZ;
	if (!rc)
		rc = spng_decode_image(ctx, dst, len, fmt, 0);
	spng_ctx_free(ctx);
	if (rc)
		return fail(error, std::string(path) + ": cannot decode (corrupt PNG data?): " + spng_strerror(rc));
	if (grey && fmt == SPNG_FMT_RGB8) {
		// Grey + alpha decoded as RGB (R = G = B): keep one channel.
		for (size_t i = 0; i < pixels; ++i)
			dst[i] = dst[i * 3];
	}
	channels = grey ? 1 : 3;
	return Status::ok();
}

uint64_t PngReader::arenaFallbacks() const { return arena_ ? arena_->fallbacks : 0; }

Status readImage(const std::string &path, int width, int height, Image8 &out, std::string *error)
{
	out = Image8{};
	if (width < 1 || height < 1 || width > 16384 || height > 16384)
		return fail(error, path + ": image size outside 1..16384");
	PngReader reader;
	if (Status s = reader.init(width, height); !s)
		return fail(error, path + ": " + s.message());
	std::vector<uint8_t> px(size_t(width) * size_t(height) * 3);
	int channels = 0;
	if (Status s = reader.read(path.c_str(), px.data(), px.size(), channels, error); !s)
		return s;
	px.resize(size_t(width) * size_t(height) * size_t(channels));
	out.pixels = std::move(px);
	out.width = width;
	out.height = height;
	out.channels = channels;
	return Status::ok();
}

void rgbToGrey(const uint8_t *rgb, uint8_t *grey, size_t pixels)
{
	// OpenCV's cvtColor RGB2GRAY for 8 bits: Y = (R * 4899 + G * 9617 + B * 1868 + 2^13) >> 14.
	for (size_t i = 0; i < pixels; ++i) {
		const uint32_t r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
		grey[i] = uint8_t((r * 4899u + g * 9617u + b * 1868u + (1u << 13)) >> 14);
	}
}

} // namespace pirouette::replay
