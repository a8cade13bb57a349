// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the model loader (parseModel = verifyImage + schema).
//
// Two ways in, chosen by the first input byte, so no seed corpus is needed:
//   raw   (bit 2 set): the rest of the input is the image.
//   edits (otherwise): the rest is a list of 4-byte edits {u16 offset, op,
//         value} applied to a valid built-in image (signed with a fixed test
//         key when bit 1 is set). op bit 0: set the byte, else xor it; op
//         bit 1: write a u32 (value, or 0xffffffff for 255) at offset & ~3.
// Bit 0 recomputes every checksum after the edits (testutil::reseal), so
// mutations get past the CRCs and reach the structural and schema checks.
// Bit 3 truncates the image to a length taken from the last two bytes.
// Every accepted image is read through its views end to end, so ASan sees
// any view that reaches outside the buffer.

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <sodium.h>

#include "pirouette/model/model.h"

#include "../tracker/model/model_fixture.h"
#include "reseal.h"

using namespace pirouette;

namespace {

image::ImageBuffer gPlain, gSigned;
uint8_t gPk[crypto_sign_PUBLICKEYBYTES], gSk[crypto_sign_SECRETKEYBYTES];

float touch(const model::ModelView &v)
{
	float acc = 0;
	acc += v.pseudoInputs().sum() + v.meanWeights().sum() + v.varianceMatrix().sum();
	acc += v.outputMean().sum() + v.outputScale().sum() + v.protoWeights().sum() + v.protoMeans().sum();
	for (uint32_t k = 0; k < v.dims().prototypes; ++k)
		acc += v.protoCov(k).sum() + v.protoChol(k).sum();
	acc += float(v.tau().sum()) + v.gamma().sum() + v.initial().sum();
	for (const auto &b : v.blobs())
		acc += b.weight + b.mean[0];
	for (const auto &d : v.dofs())
		acc += d.minRad + float(strlen(d.name));
	for (const auto &s : v.segments())
		acc += float(s.parent + int(strlen(s.name)));
	for (float f : v.bodyFlat())
		acc += f;
	acc += v.param("particles", 0) + v.body().radius[0];
	return acc;
}

} // namespace

extern "C" int LLVMFuzzerInitialize(int *, char ***)
{
	if (sodium_init() < 0)
		abort();
	uint8_t seed[crypto_sign_SEEDBYTES] = { 42 };
	crypto_sign_seed_keypair(gPk, gSk, seed);
	model::WriteOptions o = model::fixture::fixedOptions();
	if (!model::encodeModelImage(model::fixture::smallModel(), o, gPlain))
		abort();
	o.secretKey = gSk;
	if (!model::encodeModelImage(model::fixture::smallModel(), o, gSigned))
		abort();
	return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (size < 1)
		return 0;
	const uint8_t mode = data[0];
	image::ImageBuffer img;
	if (mode & 4) {
		img.assign(data + 1, data + size);
	} else {
		img = (mode & 2) ? gSigned : gPlain;
		for (size_t i = 1; i + 4 <= size; i += 4) {
			const size_t off = (size_t(data[i]) | size_t(data[i + 1]) << 8) % img.size();
			const uint8_t op = data[i + 2], val = data[i + 3];
			if (op & 2) {
				const uint32_t w = val == 255 ? 0xffffffffu : val;
				const size_t at = off & ~size_t(3);
				if (at + 4 <= img.size())
					memcpy(img.data() + at, &w, 4);
			} else if (op & 1) {
				img[off] = val;
			} else {
				img[off] ^= val;
			}
		}
	}
	if ((mode & 8) && size >= 3) {
		const size_t n = size_t(data[size - 2]) | size_t(data[size - 1]) << 8;
		if (n < img.size())
			img.resize(n);
	}
	if (mode & 1)
		image::testutil::reseal(img, (mode & 2) ? gSk : nullptr);

	// Aligned copy, exactly img.size() long so reads past it trap.
	void *mem = nullptr;
	if (posix_memalign(&mem, image::kImageAlign, img.size() ? img.size() : 1))
		return 0;
	uint8_t *buf = static_cast<uint8_t *>(mem);
	if (!img.empty())
		memcpy(buf, img.data(), img.size());
	model::LoadOptions opts;
	if (mode & 16)
		opts.publicKey = gPk;
	if (mode & 32)
		opts.allowTrailingBytes = true;
	model::ModelView v;
	image::Diagnostic why;
	volatile float sink = 0;
	if (model::parseModel({ buf, img.size() }, opts, v, &why))
		sink = touch(v);
	else if (!why.message()[0])
		abort(); // every refusal must say why
	(void)sink;
	free(buf);
	return 0;
}
