// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pirouette/common/status.h"
#include "pirouette/image/buffer.h"
#include "pirouette/image/diagnostic.h"
#include "pirouette/image/format.h"

namespace pirouette::image {

// CRC32C (Castagnoli), as used per section and for the header and table.
uint32_t crc32c(const void *data, size_t size, uint32_t crc = 0);
// SHA-256 (libsodium crypto_hash_sha256).
std::array<uint8_t, 32> sha256(const void *data, size_t size);

struct VerifyOptions {
	// Ed25519 public key (32 bytes). When set, an unsigned or wrongly signed
	// image is refused; when not set a signature is not checked (there is
	// nothing to check it against) but the image must still be intact.
	const uint8_t *publicKey = nullptr;
	uint32_t expectSchemaId = 0; // 0 = any
	// Bytes after imageSize are allowed (a flash partition is larger than the
	// image it holds); a regular file must end exactly at imageSize.
	bool allowTrailingBytes = false;
};

// A verified image: header, section table and sections, all pointing into
// the caller's bytes (zero copy).
class ImageView
{
public:
	const ImageHeader &header() const { return *header_; }
	std::span<const SectionEntry> sections() const { return { table_, header_->sectionCount }; }
	const SectionEntry *find(uint32_t id) const;
	std::span<const uint8_t> bytes(const SectionEntry &e) const { return base_.subspan(e.offset, e.size); }
	std::span<const uint8_t> image() const { return base_; }
	const uint8_t *digest() const { return base_.data() + header_->payloadSize; }
	bool isSigned() const { return header_->flags & kFlagSigned; }
	bool signatureChecked() const { return signatureChecked_; }
	bool isValid() const { return header_ != nullptr; }

private:
	friend Status verifyImage(std::span<const uint8_t>, const VerifyOptions &, ImageView &, Diagnostic *);
	std::span<const uint8_t> base_;
	const ImageHeader *header_ = nullptr;
	const SectionEntry *table_ = nullptr;
	bool signatureChecked_ = false;
};

// Checks, in this order, each with its own message: alignment of bytes.data()
// (kImageAlign; refused, never read), size for a header, magic,
// endianness, format version, header size, header CRC, flags, reserved bytes,
// image size vs the bytes present, section count, table CRC, each section
// (type, shape, size overflow, alignment, bounds, order/overlap, duplicate id,
// CRC), zero padding, SHA-256, signature. Nothing is dereferenced before its
// bounds are known. Never allocates.
Status verifyImage(std::span<const uint8_t> bytes, const VerifyOptions &opts, ImageView &out,
		   Diagnostic *why = nullptr);

// Builds an image in memory (host side).
class ImageBuilder
{
public:
	ImageBuilder(uint32_t schemaId, uint32_t schemaVersion);
	void setDim(uint32_t index, uint32_t value);
	void setProducerVersion(uint32_t v) { producerVersion_ = v; }
	void setCreated(uint64_t unixSeconds) { created_ = unixSeconds; }
	void setSourceHash(const std::array<uint8_t, 32> &h) { sourceHash_ = h; }
	// Copies the data; false if the id is already present, the table is full
	// or size != rows * cols * elemSize.
	bool addSection(uint32_t id, ElemType type, uint32_t rows, uint32_t cols, const void *data, size_t size);
	// Lays out, checksums and (with a 64-byte libsodium secret key) signs.
	ImageBuffer finish(const uint8_t *secretKey = nullptr) const;

private:
	struct Pending {
		SectionEntry entry;
		std::vector<uint8_t> data;
	};
	uint32_t schemaId_;
	uint32_t schemaVersion_;
	uint32_t producerVersion_ = 0;
	uint64_t created_ = 0;
	std::array<uint8_t, 32> sourceHash_ = {};
	uint32_t dims_[kDimCount] = {};
	std::vector<Pending> sections_;
};

// Re-signs an existing (verified) image with secretKey, or strips the
// signature with secretKey == nullptr; out is a new, complete image.
Status resignImage(std::span<const uint8_t> bytes, const uint8_t *secretKey, ImageBuffer &out,
		   Diagnostic *why = nullptr);

// Ed25519 keys (libsodium): public 32 bytes, secret 64 bytes.
constexpr size_t kPublicKeySize = 32;
constexpr size_t kSecretKeySize = 64;
void generateKeyPair(uint8_t publicKey[kPublicKeySize], uint8_t secretKey[kSecretKeySize]);
// A libsodium Ed25519 secret key is seed + public key: true if its public
// half is the one its seed derives (a mismatched pair signs images that
// never verify). publicKey, if not null, receives the derived public key.
bool secretKeyConsistent(const uint8_t secretKey[kSecretKeySize], uint8_t *publicKey = nullptr);
// Reads/writes a key as a single line of lowercase hex (a key file).
bool parseHexKey(const char *text, uint8_t *out, size_t size);

} // namespace pirouette::image
