// SPDX-License-Identifier: Apache-2.0
#include <cctype>
#include <cstring>

#include <sodium.h>

#include "pirouette/image/image.h"

namespace pirouette::image {

static_assert(kPublicKeySize == crypto_sign_PUBLICKEYBYTES);
static_assert(kSecretKeySize == crypto_sign_SECRETKEYBYTES);
static_assert(kSignatureSize == crypto_sign_BYTES);
static_assert(kDigestSize == crypto_hash_sha256_BYTES);

std::array<uint8_t, 32> sha256(const void *data, size_t size)
{
	std::array<uint8_t, 32> out;
	crypto_hash_sha256(out.data(), static_cast<const unsigned char *>(data), size);
	return out;
}

void generateKeyPair(uint8_t publicKey[kPublicKeySize], uint8_t secretKey[kSecretKeySize])
{
	if (sodium_init() < 0)
		abort(); // no entropy source: nothing sensible to continue with
	crypto_sign_keypair(publicKey, secretKey);
}

bool secretKeyConsistent(const uint8_t secretKey[kSecretKeySize], uint8_t *publicKey)
{
	if (sodium_init() < 0)
		abort();
	uint8_t seed[crypto_sign_SEEDBYTES], pk[kPublicKeySize], sk[kSecretKeySize];
	crypto_sign_ed25519_sk_to_seed(seed, secretKey);
	crypto_sign_seed_keypair(pk, sk, seed);
	const bool ok = sodium_memcmp(pk, secretKey + crypto_sign_SEEDBYTES, kPublicKeySize) == 0;
	if (publicKey)
		memcpy(publicKey, pk, kPublicKeySize);
	sodium_memzero(seed, sizeof(seed));
	sodium_memzero(sk, sizeof(sk));
	return ok;
}

bool parseHexKey(const char *text, uint8_t *out, size_t size)
{
	while (*text && isspace(static_cast<unsigned char>(*text)))
		++text;
	size_t binLen = 0;
	const char *end = nullptr;
	if (sodium_hex2bin(out, size, text, strlen(text), nullptr, &binLen, &end) != 0 || binLen != size)
		return false;
	while (*end) {
		if (!isspace(static_cast<unsigned char>(*end)))
			return false;
		++end;
	}
	return true;
}

} // namespace pirouette::image
