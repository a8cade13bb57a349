// SPDX-License-Identifier: Apache-2.0
#include <cstring>

#include <sodium.h>

#include "pirouette/image/image.h"

namespace pirouette::image {
namespace {

constexpr uint64_t alignUp(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

// Fills size, CRCs and digest (and the signature) of a laid-out image whose
// header fields other than the checksums are already set.
void seal(ImageBuffer &img, const uint8_t *secretKey)
{
	ImageHeader h;
	memcpy(&h, img.data(), sizeof(h));
	h.flags = secretKey ? (h.flags | kFlagSigned) : (h.flags & ~kFlagSigned);
	h.imageSize = h.payloadSize + kDigestSize + (secretKey ? kSignatureSize : 0);
	h.tableCrc32c = crc32c(img.data() + kHeaderSize, size_t(h.sectionCount) * kSectionEntrySize);
	memcpy(img.data(), &h, sizeof(h));
	h.headerCrc32c = crc32c(img.data(), offsetof(ImageHeader, headerCrc32c));
	memcpy(img.data(), &h, sizeof(h));
	img.resize(h.imageSize);
	if (sodium_init() < 0)
		abort();
	crypto_hash_sha256(img.data() + h.payloadSize, img.data(), h.payloadSize);
	if (secretKey)
		crypto_sign_detached(img.data() + h.payloadSize + kDigestSize, nullptr, img.data() + h.payloadSize,
				     kDigestSize, secretKey);
}

} // namespace

ImageBuilder::ImageBuilder(uint32_t schemaId, uint32_t schemaVersion)
	: schemaId_(schemaId), schemaVersion_(schemaVersion)
{
}

void ImageBuilder::setDim(uint32_t index, uint32_t value)
{
	if (index < kDimCount)
		dims_[index] = value;
}

bool ImageBuilder::addSection(uint32_t id, ElemType type, uint32_t rows, uint32_t cols, const void *data, size_t size)
{
	if (sections_.size() >= kMaxSections)
		return false;
	for (const Pending &p : sections_)
		if (p.entry.id == id)
			return false;
	if (uint64_t(rows) * cols * elemSize(type) != size)
		return false;
	Pending p{};
	p.entry.id = id;
	p.entry.elemType = static_cast<uint32_t>(type);
	p.entry.size = size;
	p.entry.rows = rows;
	p.entry.cols = cols;
	p.entry.crc32c = crc32c(data, size);
	p.data.assign(static_cast<const uint8_t *>(data), static_cast<const uint8_t *>(data) + size);
	sections_.push_back(std::move(p));
	return true;
}

ImageBuffer ImageBuilder::finish(const uint8_t *secretKey) const
{
	uint64_t cursor = alignUp(kHeaderSize + sections_.size() * kSectionEntrySize, kSectionAlign);
	std::vector<SectionEntry> table;
	for (const Pending &p : sections_) {
		SectionEntry e = p.entry;
		e.offset = cursor;
		table.push_back(e);
		cursor = alignUp(cursor + e.size, kSectionAlign);
	}
	ImageBuffer img(cursor, 0);

	ImageHeader h{};
	memcpy(h.magic, kMagic, sizeof(kMagic));
	h.formatVersion = kFormatVersion;
	h.headerSize = kHeaderSize;
	h.endianTag = kEndianTag;
	h.sectionCount = uint32_t(sections_.size());
	h.payloadSize = cursor;
	h.createdUnixSeconds = created_;
	h.producerVersion = producerVersion_;
	h.schemaId = schemaId_;
	h.schemaVersion = schemaVersion_;
	memcpy(h.sourceHash, sourceHash_.data(), sizeof(h.sourceHash));
	memcpy(h.dims, dims_, sizeof(h.dims));
	memcpy(img.data(), &h, sizeof(h));
	if (!table.empty())
		memcpy(img.data() + kHeaderSize, table.data(), table.size() * kSectionEntrySize);
	for (size_t i = 0; i < sections_.size(); ++i)
		if (!sections_[i].data.empty())
			memcpy(img.data() + table[i].offset, sections_[i].data.data(), sections_[i].data.size());
	seal(img, secretKey);
	return img;
}

Status resignImage(std::span<const uint8_t> bytes, const uint8_t *secretKey, ImageBuffer &out, Diagnostic *why)
{
	ImageView view;
	Status s = verifyImage(bytes, VerifyOptions{}, view, why);
	if (!s)
		return s;
	uint8_t pk[kPublicKeySize];
	if (secretKey && !secretKeyConsistent(secretKey, pk))
		return fail(why, Status::error(-EINVAL, "inconsistent secret key"),
			    "secret key: its public half does not match its seed (not a key pair from keygen); "
			    "nothing signed");
	out.assign(bytes.begin(), bytes.begin() + view.header().payloadSize);
	seal(out, secretKey);
	if (secretKey) {
		// Proof that the result verifies against the key's public half.
		VerifyOptions vo;
		vo.publicKey = pk;
		ImageView check;
		Diagnostic local;
		if (!verifyImage(out, vo, check, &local)) {
			out.clear();
			return fail(why, Status::error(-EINVAL, "signature does not verify"),
				    "signed image does not verify: %s", local.message());
		}
	}
	return Status::ok();
}

} // namespace pirouette::image
