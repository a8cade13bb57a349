// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

// Allocation tripwire for tests that prove a hot path never allocates.
// Link the `tracker_core_tripwire` target into the TEST binary only: it
// replaces the global operator new/delete (all forms) and, outside sanitizer
// builds, malloc/calloc/realloc/memalign (forwarding to glibc's __libc_*),
// counting every allocation made while armed. arm() also switches off Eigen's
// run-time malloc permission (EIGEN_RUNTIME_NO_MALLOC is defined for users of
// the target), so an Eigen temporary asserts at its site in debug builds.
//
// The count is global (all threads): arm only while the code under test runs.
// Under ASan/UBSan malloc itself belongs to the sanitizer and is not hooked;
// operator new still is, and Eigen's guard still asserts (debug builds).
namespace pirouette::core::tripwire {

void arm();
void disarm();
bool armed();
uint64_t allocations();     // allocations seen while armed, since reset()
uint64_t lastAllocationBytes(); // size of the most recent one, for messages
void reset();
bool mallocHooked();        // false in sanitizer builds (see above)

class Scope
{
public:
	Scope() { arm(); }
	~Scope() { disarm(); }
	Scope(const Scope &) = delete;
	Scope &operator=(const Scope &) = delete;
};

} // namespace pirouette::core::tripwire
