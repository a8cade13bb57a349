// SPDX-License-Identifier: Apache-2.0
#pragma once

// On-disk layout of a Pirouette image (docs/model-image.md, byte by byte).
// Everything is little-endian; the box (aarch64) and the host (x86-64) are
// both little-endian, so the structs below are read in place from the
// mapping, after every field has been validated.
//
//   [0, 256)                 ImageHeader
//   [256, 256 + 48 n)        SectionEntry[n]
//   sections                 each at a 64-byte aligned offset, zero padding between
//   [payloadSize, +32)       SHA-256 of bytes [0, payloadSize)
//   [payloadSize+32, +64)    Ed25519 signature of that digest (if kFlagSigned)
//   imageSize = payloadSize + 32 (+ 64)

#include <bit>
#include <cstddef>
#include <cstdint>

namespace pirouette::image {

static_assert(std::endian::native == std::endian::little, "the image is read in place: little-endian only");

constexpr uint8_t kMagic[8] = { 'P', 'I', 'R', 'O', 'U', 'I', 'M', 'G' };
constexpr uint16_t kFormatVersion = 1;
constexpr uint32_t kEndianTag = 0x01020304u; // reads 0x04030201 on a byte-swapped image
constexpr uint32_t kHeaderSize = 256;
constexpr uint32_t kSectionEntrySize = 48;
constexpr uint32_t kSectionAlign = 64;
constexpr uint32_t kDigestSize = 32;
constexpr uint32_t kSignatureSize = 64;
constexpr uint32_t kMaxSections = 64;
constexpr uint32_t kDimCount = 32;
constexpr uint64_t kMaxImageSize = uint64_t(1) << 32; // 4 GiB: far above any model
// Alignment of the first byte of an image in memory. The header, the section
// table (uint64_t fields) and the sections (float/int32 arrays, records) are
// read in place, and a misaligned uint64_t load is undefined behaviour (it
// faults on some ARM cores). mmap gives a page; in-memory copies use
// ImageBuffer (buffer.h). 16 also leaves 128-bit SIMD loads of a section safe.
constexpr size_t kImageAlign = 16;

constexpr uint32_t kFlagSigned = 1u << 0;
constexpr uint32_t kKnownFlags = kFlagSigned;

constexpr uint32_t fourcc(const char (&s)[5])
{
	return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
	       uint32_t(uint8_t(s[3])) << 24;
}

enum class ElemType : uint32_t {
	F32 = 1,
	I32 = 2,
	U8 = 3, // raw bytes or fixed-layout records (rows = count, cols = record size)
};
inline constexpr uint32_t elemSize(ElemType t)
{
	switch (t) {
	case ElemType::F32:
	case ElemType::I32:
		return 4;
	case ElemType::U8:
		return 1;
	}
	return 0;
}

struct ImageHeader {
	uint8_t magic[8];            // 0   "PIROUIMG"
	uint16_t formatVersion;      // 8   kFormatVersion
	uint16_t headerSize;         // 10  kHeaderSize
	uint32_t endianTag;          // 12  kEndianTag
	uint32_t flags;              // 16  kFlag*
	uint32_t sectionCount;       // 20  1..kMaxSections
	uint64_t imageSize;          // 24  total bytes incl. digest and signature
	uint64_t payloadSize;        // 32  bytes covered by the digest
	uint64_t createdUnixSeconds; // 40
	uint32_t producerVersion;    // 48  (major << 16) | (minor << 8) | patch
	uint32_t schemaId;           // 52  fourcc of the content schema ("PMDL" = model)
	uint32_t schemaVersion;      // 56
	uint32_t tableCrc32c;        // 60  CRC32C of the section table
	uint8_t sourceHash[32];      // 64  SHA-256 of the training data + config
	uint32_t dims[kDimCount];    // 96  dimensions and capacities, meaning set by the schema
	uint8_t reserved[28];        // 224 zero
	uint32_t headerCrc32c;       // 252 CRC32C of bytes [0, 252)
};
static_assert(sizeof(ImageHeader) == kHeaderSize);
static_assert(offsetof(ImageHeader, dims) == 96);
static_assert(offsetof(ImageHeader, headerCrc32c) == 252);

struct SectionEntry {
	uint32_t id;          // 0  fourcc, unique within the image
	uint32_t elemType;    // 4  ElemType
	uint64_t offset;      // 8  from the start of the image, kSectionAlign-aligned
	uint64_t size;        // 16 bytes == rows * cols * elemSize
	uint32_t rows;        // 24
	uint32_t cols;        // 28
	uint32_t crc32c;      // 32 CRC32C of the section bytes
	uint32_t reserved[3]; // 36 zero
};
static_assert(sizeof(SectionEntry) == kSectionEntrySize);

} // namespace pirouette::image
