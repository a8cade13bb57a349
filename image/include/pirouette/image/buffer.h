// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#include "pirouette/image/format.h"

namespace pirouette::image {

// Allocates storage aligned to Align bytes (C++17 aligned operator new).
// std::allocator only guarantees alignof(std::max_align_t), which is 8 on
// 32-bit ARM glibc: too little for an image read in place (kImageAlign).
template<typename T, size_t Align>
class AlignedAllocator
{
public:
	static_assert(Align >= alignof(T) && (Align & (Align - 1)) == 0, "Align: a power of two >= alignof(T)");
	using value_type = T;
	// Spelt out: the default rebind cannot deduce the size_t parameter.
	template<typename U>
	struct rebind {
		using other = AlignedAllocator<U, Align>;
	};

	AlignedAllocator() noexcept = default;
	template<typename U>
	AlignedAllocator(const AlignedAllocator<U, Align> &) noexcept
	{
	}

	T *allocate(size_t n)
	{
		if (n > SIZE_MAX / sizeof(T))
			throw std::bad_array_new_length();
		return static_cast<T *>(::operator new(n * sizeof(T), std::align_val_t(Align)));
	}
	// Unsized: clang (the fuzz build) declares sized delete only with -fsized-deallocation.
	void deallocate(T *p, size_t) noexcept { ::operator delete(p, std::align_val_t(Align)); }

	template<typename U>
	bool operator==(const AlignedAllocator<U, Align> &) const noexcept
	{
		return true;
	}
};

// An image held in memory (built, re-signed, or read from a file): its first
// byte is kImageAlign-aligned on every target, as verifyImage() requires.
// Use it wherever image bytes are built or copied; a mapping is page-aligned
// already.
using ImageBuffer = std::vector<uint8_t, AlignedAllocator<uint8_t, kImageAlign>>;

} // namespace pirouette::image
