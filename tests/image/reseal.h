// SPDX-License-Identifier: Apache-2.0
#pragma once

// Recomputes every checksum of an image after a test (or the fuzzer) edited
// a field on purpose, so the edit reaches the check that should catch it
// instead of dying at the first CRC. Tolerates garbage: only what lies inside
// the buffer is touched. Test-only: a field image is never "repaired".

#include <cstdint>
#include <cstring>
#include <span>

#include <sodium.h>

#include "pirouette/image/format.h"
#include "pirouette/image/image.h"

namespace pirouette::image::testutil {

inline void reseal(std::span<uint8_t> img, const uint8_t *secretKey = nullptr)
{
	if (img.size() < kHeaderSize)
		return;
	ImageHeader h;
	memcpy(&h, img.data(), sizeof(h));
	const uint64_t n = h.sectionCount < kMaxSections ? h.sectionCount : kMaxSections;
	const uint64_t tableEnd = kHeaderSize + n * kSectionEntrySize;
	if (tableEnd <= img.size()) {
		for (uint64_t i = 0; i < n; ++i) {
			SectionEntry e;
			memcpy(&e, img.data() + kHeaderSize + i * kSectionEntrySize, sizeof(e));
			if (e.offset <= img.size() && e.size <= img.size() - e.offset) {
				e.crc32c = crc32c(img.data() + e.offset, e.size);
				memcpy(img.data() + kHeaderSize + i * kSectionEntrySize, &e, sizeof(e));
			}
		}
		h.tableCrc32c = crc32c(img.data() + kHeaderSize, tableEnd - kHeaderSize);
	}
	memcpy(img.data(), &h, sizeof(h));
	h.headerCrc32c = crc32c(img.data(), offsetof(ImageHeader, headerCrc32c));
	memcpy(img.data(), &h, sizeof(h));
	if (h.payloadSize <= img.size() && img.size() - h.payloadSize >= kDigestSize) {
		crypto_hash_sha256(img.data() + h.payloadSize, img.data(), h.payloadSize);
		if (secretKey && img.size() - h.payloadSize >= kDigestSize + kSignatureSize)
			crypto_sign_detached(img.data() + h.payloadSize + kDigestSize, nullptr,
					     img.data() + h.payloadSize, kDigestSize, secretKey);
	}
}

} // namespace pirouette::image::testutil
