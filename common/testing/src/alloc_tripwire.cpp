// SPDX-License-Identifier: Apache-2.0
#ifndef EIGEN_RUNTIME_NO_MALLOC
#define EIGEN_RUNTIME_NO_MALLOC
#endif
#include "pirouette/common/testing/alloc_tripwire.h"

#include <atomic>
#include <cstdlib>
#include <new>

#include <Eigen/Core>

// GCC spells it __SANITIZE_ADDRESS__, clang __has_feature(address_sanitizer).
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define PIROUETTE_TRIPWIRE_SANITIZER 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || defined(PIROUETTE_TRIPWIRE_SANITIZER)
#define PIROUETTE_TRIPWIRE_MALLOC 0
#else
#define PIROUETTE_TRIPWIRE_MALLOC 1
#endif

namespace pirouette::common::tripwire {
namespace {
std::atomic<bool> gArmed{ false };
std::atomic<uint64_t> gCount{ 0 };
std::atomic<uint64_t> gLastBytes{ 0 };
// operator new calls malloc: count it once, not twice.
thread_local int tInNew = 0;

inline void note(size_t bytes)
{
	if (tInNew)
		return;
	if (gArmed.load(std::memory_order_relaxed)) {
		gCount.fetch_add(1, std::memory_order_relaxed);
		gLastBytes.store(bytes, std::memory_order_relaxed);
	}
}
} // namespace

void arm()
{
	Eigen::internal::set_is_malloc_allowed(false);
	gArmed.store(true);
}

void disarm()
{
	gArmed.store(false);
	Eigen::internal::set_is_malloc_allowed(true);
}

bool armed() { return gArmed.load(); }
uint64_t allocations() { return gCount.load(); }
uint64_t lastAllocationBytes() { return gLastBytes.load(); }
void reset() { gCount.store(0); }
bool mallocHooked() { return PIROUETTE_TRIPWIRE_MALLOC != 0; }

} // namespace pirouette::common::tripwire

using pirouette::common::tripwire::note;
using pirouette::common::tripwire::tInNew;

#if PIROUETTE_TRIPWIRE_MALLOC
extern "C" {
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void *__libc_memalign(size_t, size_t);
void __libc_free(void *);

void *malloc(size_t n)
{
	note(n);
	return __libc_malloc(n);
}
void *calloc(size_t a, size_t b)
{
	note(a * b);
	return __libc_calloc(a, b);
}
void *realloc(void *p, size_t n)
{
	note(n);
	return __libc_realloc(p, n);
}
void *memalign(size_t align, size_t n)
{
	note(n);
	return __libc_memalign(align, n);
}
void *aligned_alloc(size_t align, size_t n)
{
	note(n);
	return __libc_memalign(align, n);
}
int posix_memalign(void **out, size_t align, size_t n)
{
	note(n);
	void *p = __libc_memalign(align, n);
	if (!p)
		return 12; // ENOMEM
	*out = p;
	return 0;
}
void free(void *p) { __libc_free(p); }
}
#endif

namespace {
void *countedNew(size_t n)
{
	note(n);
	tInNew++;
	void *p = std::malloc(n ? n : 1);
	tInNew--;
	if (!p)
		throw std::bad_alloc();
	return p;
}
void *countedNewAligned(size_t n, std::align_val_t a)
{
	note(n);
	tInNew++;
	void *p = nullptr;
	size_t align = size_t(a) < sizeof(void *) ? sizeof(void *) : size_t(a);
	if (posix_memalign(&p, align, n ? n : 1) != 0)
		p = nullptr;
	tInNew--;
	if (!p)
		throw std::bad_alloc();
	return p;
}
} // namespace

void *operator new(size_t n) { return countedNew(n); }
void *operator new[](size_t n) { return countedNew(n); }
void *operator new(size_t n, const std::nothrow_t &) noexcept
{
	try {
		return countedNew(n);
	} catch (...) {
		return nullptr;
	}
}
void *operator new[](size_t n, const std::nothrow_t &) noexcept
{
	try {
		return countedNew(n);
	} catch (...) {
		return nullptr;
	}
}
void *operator new(size_t n, std::align_val_t a) { return countedNewAligned(n, a); }
void *operator new[](size_t n, std::align_val_t a) { return countedNewAligned(n, a); }
void operator delete(void *p) noexcept { std::free(p); }
void operator delete[](void *p) noexcept { std::free(p); }
void operator delete(void *p, size_t) noexcept { std::free(p); }
void operator delete[](void *p, size_t) noexcept { std::free(p); }
void operator delete(void *p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void *p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void *p, size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void *p, size_t, std::align_val_t) noexcept { std::free(p); }
