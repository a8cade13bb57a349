// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

// Allocation tripwire for tests that prove a hot path never allocates, the one
// used by every no-allocation test (tracker core, evidence, hardware path).
// Link the `common_testing` target into a TEST binary only (the configure-time
// layering check refuses anything else): it replaces the global operator
// new/delete (all forms) and, outside sanitizer builds, malloc/calloc/realloc/
// memalign/aligned_alloc/posix_memalign (forwarding to glibc's __libc_*),
// counting every allocation made while armed. arm() also switches off Eigen's
// run-time malloc permission (EIGEN_RUNTIME_NO_MALLOC is defined for users of
// the target), so an Eigen temporary created in the test's own translation
// units asserts at its site in builds with assertions.
//
// The count is global (all threads): arm only while the code under test runs.
// Under ASan malloc itself belongs to the sanitizer and is not hooked;
// operator new still is, and Eigen's guard still asserts.
namespace pirouette::common::tripwire {

void arm();
void disarm();
bool armed();
uint64_t allocations();         // allocations seen while armed, since reset()
uint64_t lastAllocationBytes(); // size of the most recent one, for messages
void reset();
bool mallocHooked(); // false in sanitizer builds (see above)

class Scope
{
public:
	Scope() { arm(); }
	~Scope() { disarm(); }
	Scope(const Scope &) = delete;
	Scope &operator=(const Scope &) = delete;
};

} // namespace pirouette::common::tripwire
