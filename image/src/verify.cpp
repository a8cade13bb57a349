// SPDX-License-Identifier: Apache-2.0
#include <cinttypes>
#include <cstring>

#include <sodium.h>

#include "pirouette/image/image.h"

namespace pirouette::image {
namespace {

constexpr uint64_t alignUp(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

bool allZero(const uint8_t *p, size_t n)
{
	for (size_t i = 0; i < n; ++i)
		if (p[i])
			return false;
	return true;
}

void idText(uint32_t id, char out[5])
{
	for (int i = 0; i < 4; ++i) {
		char c = char((id >> (8 * i)) & 0xff);
		out[i] = (c >= 0x20 && c < 0x7f) ? c : '?';
	}
	out[4] = '\0';
}

} // namespace

const SectionEntry *ImageView::find(uint32_t id) const
{
	for (const SectionEntry &e : sections())
		if (e.id == id)
			return &e;
	return nullptr;
}

Status verifyImage(std::span<const uint8_t> bytes, const VerifyOptions &opts, ImageView &out, Diagnostic *why)
{
	out = ImageView();
	const uint8_t *base = bytes.data();
	const uint64_t avail = bytes.size();

	// Before anything is read: the header and table are read in place below.
	if (const size_t off = reinterpret_cast<uintptr_t>(base) % kImageAlign)
		return fail(
			why, Status::error(-EINVAL, "misaligned buffer"),
			"image buffer not %zu-byte aligned (address %% %zu = %zu): use image::ImageBuffer or a mapping",
			kImageAlign, kImageAlign, off);
	if (avail < kHeaderSize)
		return fail(why, Status::error(-EBADMSG, "image too short"),
			    "image too short: %" PRIu64 " bytes, a header needs %u", avail, kHeaderSize);
	ImageHeader h;
	memcpy(&h, base, sizeof(h)); // by value: the checks below read a stable copy

	if (memcmp(h.magic, kMagic, sizeof(kMagic)) != 0) {
		if (allZero(base, kHeaderSize) || (h.magic[0] == 0xff && h.magic[1] == 0xff))
			return fail(why, Status::error(-ENODATA, "empty slot"),
				    "no image: header is erased (all 0x%02x), slot empty or being written", h.magic[0]);
		return fail(why, Status::error(-EBADMSG, "bad magic"),
			    "bad magic: not a Pirouette image (expected \"PIROUIMG\")");
	}
	if (h.endianTag != kEndianTag) {
		if (h.endianTag == __builtin_bswap32(kEndianTag))
			return fail(why, Status::error(-EBADMSG, "wrong endianness"),
				    "wrong endianness: image is big-endian (tag 0x%08x), this reader is little-endian",
				    h.endianTag);
		return fail(why, Status::error(-EBADMSG, "bad endianness tag"),
			    "bad endianness tag 0x%08x (expected 0x%08x)", h.endianTag, kEndianTag);
	}
	if (h.formatVersion != kFormatVersion)
		return fail(why, Status::error(-EPROTO, "unsupported format version"),
			    "unsupported format version %u (this build reads version %u)", h.formatVersion,
			    kFormatVersion);
	if (h.headerSize != kHeaderSize)
		return fail(why, Status::error(-EBADMSG, "bad header size"), "bad header size %u (expected %u)",
			    h.headerSize, kHeaderSize);
	const uint32_t hcrc = crc32c(base, offsetof(ImageHeader, headerCrc32c));
	if (hcrc != h.headerCrc32c)
		return fail(why, Status::error(-EBADMSG, "header checksum mismatch"),
			    "header CRC32C mismatch: stored 0x%08x, computed 0x%08x", h.headerCrc32c, hcrc);
	if (h.flags & ~kKnownFlags)
		return fail(why, Status::error(-EBADMSG, "unknown flags"), "unknown header flags 0x%08x",
			    h.flags & ~kKnownFlags);
	if (!allZero(h.reserved, sizeof(h.reserved)))
		return fail(why, Status::error(-EBADMSG, "reserved header bytes set"),
			    "reserved header bytes are not zero");
	if (opts.expectSchemaId && h.schemaId != opts.expectSchemaId) {
		char got[5], want[5];
		idText(h.schemaId, got);
		idText(opts.expectSchemaId, want);
		return fail(why, Status::error(-EPROTO, "wrong schema"), "wrong schema '%s' (expected '%s')", got,
			    want);
	}

	// Sizes: everything below is bounded by payloadSize <= imageSize <= avail.
	const bool isSigned = h.flags & kFlagSigned;
	const uint64_t trailer = kDigestSize + (isSigned ? kSignatureSize : 0);
	if (h.imageSize > kMaxImageSize)
		return fail(why, Status::error(-EFBIG, "image too large"),
			    "image size %" PRIu64 " above the %" PRIu64 " limit", h.imageSize, kMaxImageSize);
	if (h.payloadSize > h.imageSize || h.imageSize - h.payloadSize != trailer)
		return fail(why, Status::error(-EBADMSG, "inconsistent image size"),
			    "image size %" PRIu64 " != payload %" PRIu64 " + %" PRIu64 " trailer bytes", h.imageSize,
			    h.payloadSize, trailer);
	if (avail < h.imageSize)
		return fail(why, Status::error(-EBADMSG, "image truncated"),
			    "image truncated: %" PRIu64 " bytes present, header says %" PRIu64, avail, h.imageSize);
	if (avail > h.imageSize && !opts.allowTrailingBytes)
		return fail(why, Status::error(-EBADMSG, "trailing bytes"),
			    "%" PRIu64 " trailing bytes after the %" PRIu64 "-byte image", avail - h.imageSize,
			    h.imageSize);
	if (h.payloadSize % kSectionAlign)
		return fail(why, Status::error(-EBADMSG, "misaligned payload size"),
			    "payload size %" PRIu64 " not a multiple of %u", h.payloadSize, kSectionAlign);
	if (h.sectionCount == 0 || h.sectionCount > kMaxSections)
		return fail(why, Status::error(-EBADMSG, "bad section count"), "section count %u not in 1..%u",
			    h.sectionCount, kMaxSections);
	const uint64_t tableEnd = kHeaderSize + uint64_t(h.sectionCount) * kSectionEntrySize;
	if (tableEnd > h.payloadSize)
		return fail(why, Status::error(-EBADMSG, "section table out of bounds"),
			    "section table (%u entries) ends at %" PRIu64 ", past the payload (%" PRIu64 " bytes)",
			    h.sectionCount, tableEnd, h.payloadSize);
	const uint32_t tcrc = crc32c(base + kHeaderSize, tableEnd - kHeaderSize);
	if (tcrc != h.tableCrc32c)
		return fail(why, Status::error(-EBADMSG, "section table checksum mismatch"),
			    "section table CRC32C mismatch: stored 0x%08x, computed 0x%08x", h.tableCrc32c, tcrc);

	// Sections: known type, shape == size, aligned, in order, inside the
	// payload, unique, intact; gaps are zero padding, so every payload byte
	// is accounted for.
	const auto *table = reinterpret_cast<const SectionEntry *>(base + kHeaderSize);
	uint64_t cursor = tableEnd;
	for (uint32_t i = 0; i < h.sectionCount; ++i) {
		SectionEntry e;
		memcpy(&e, &table[i], sizeof(e));
		char name[5];
		idText(e.id, name);
		const uint32_t es = elemSize(static_cast<ElemType>(e.elemType));
		if (!es)
			return fail(why, Status::error(-EBADMSG, "bad section type"),
				    "section %u '%s': unknown element type %u", i, name, e.elemType);
		if (e.reserved[0] || e.reserved[1] || e.reserved[2])
			return fail(why, Status::error(-EBADMSG, "reserved section bytes set"),
				    "section %u '%s': reserved bytes are not zero", i, name);
		uint64_t expect = 0;
		if (__builtin_mul_overflow(uint64_t(e.rows), uint64_t(e.cols), &expect) ||
		    __builtin_mul_overflow(expect, uint64_t(es), &expect) || expect != e.size)
			return fail(why, Status::error(-EBADMSG, "section size does not match its shape"),
				    "section %u '%s': size %" PRIu64 " != %u x %u x %u bytes", i, name, e.size, e.rows,
				    e.cols, es);
		if (e.offset % kSectionAlign)
			return fail(why, Status::error(-EBADMSG, "misaligned section"),
				    "section %u '%s': offset %" PRIu64 " not %u-byte aligned", i, name, e.offset,
				    kSectionAlign);
		if (e.offset < cursor)
			return fail(why, Status::error(-EBADMSG, "overlapping sections"),
				    "section %u '%s': offset %" PRIu64 " overlaps the previous data (ends at %" PRIu64
				    ")",
				    i, name, e.offset, cursor);
		if (e.size > h.payloadSize || e.offset > h.payloadSize - e.size)
			return fail(why, Status::error(-EBADMSG, "section out of bounds"),
				    "section %u '%s': [%" PRIu64 ", +%" PRIu64 ") past the payload (%" PRIu64 " bytes)",
				    i, name, e.offset, e.size, h.payloadSize);
		for (uint32_t j = 0; j < i; ++j)
			if (table[j].id == e.id)
				return fail(why, Status::error(-EBADMSG, "duplicate section"),
					    "section %u '%s': duplicate id (also section %u)", i, name, j);
		if (!allZero(base + cursor, e.offset - cursor))
			return fail(why, Status::error(-EBADMSG, "non-zero padding"),
				    "non-zero padding before section %u '%s'", i, name);
		const uint32_t scrc = crc32c(base + e.offset, e.size);
		if (scrc != e.crc32c)
			return fail(why, Status::error(-EBADMSG, "section checksum mismatch"),
				    "section %u '%s': CRC32C mismatch: stored 0x%08x, computed 0x%08x", i, name,
				    e.crc32c, scrc);
		cursor = e.offset + e.size;
	}
	if (alignUp(cursor, kSectionAlign) != h.payloadSize)
		return fail(why, Status::error(-EBADMSG, "payload size does not match the sections"),
			    "payload size %" PRIu64 " but the last section ends at %" PRIu64, h.payloadSize, cursor);
	if (!allZero(base + cursor, h.payloadSize - cursor))
		return fail(why, Status::error(-EBADMSG, "non-zero padding"),
			    "non-zero padding after the last section");

	if (sodium_init() < 0)
		return fail(why, Status::error(-EIO, "libsodium init failed"), "libsodium could not initialise");
	uint8_t digest[kDigestSize];
	crypto_hash_sha256(digest, base, h.payloadSize);
	if (sodium_memcmp(digest, base + h.payloadSize, kDigestSize) != 0)
		return fail(why, Status::error(-EBADMSG, "SHA-256 mismatch"),
			    "image SHA-256 mismatch: the stored digest does not match the content");

	bool checked = false;
	if (opts.publicKey) {
		if (!isSigned)
			return fail(why, Status::error(-EPERM, "unsigned image refused"),
				    "unsigned image refused: a public key is configured");
		if (crypto_sign_verify_detached(base + h.payloadSize + kDigestSize, digest, kDigestSize,
						opts.publicKey) != 0)
			return fail(why, Status::error(-EPERM, "bad signature"),
				    "Ed25519 signature does not verify with the configured public key");
		checked = true;
	}

	out.base_ = bytes.first(h.imageSize);
	out.header_ = reinterpret_cast<const ImageHeader *>(base);
	out.table_ = table;
	out.signatureChecked_ = checked;
	return Status::ok();
}

} // namespace pirouette::image
