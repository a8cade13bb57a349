// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdarg>
#include <cstddef>
#include <cstdio>

#include "pirouette/common/status.h"

namespace pirouette::image {

// Why an image was refused, with the numbers that prove it ("section 'GPW '
// rows 12 != header M 10"). Status carries only a static message, so the
// detail goes into a fixed buffer: formatting it never allocates, which keeps
// the loader usable from a box-side init() path.
class Diagnostic
{
public:
	static constexpr size_t kCapacity = 256;

	bool ok() const { return status_.isOk(); }
	const Status &status() const { return status_; }
	const char *message() const { return text_[0] ? text_ : status_.message(); }

	// Records the failure and returns its status, so call sites can write
	// `return why->fail(...)`. The first failure wins: later calls do not
	// overwrite the reason the caller will print.
	Status fail(Status s, const char *fmt, ...) __attribute__((format(printf, 3, 4)))
	{
		if (!status_.isOk())
			return s;
		status_ = s;
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(text_, sizeof(text_), fmt, ap);
		va_end(ap);
		return s;
	}

	void clear()
	{
		status_ = Status::ok();
		text_[0] = '\0';
	}

private:
	Status status_;
	char text_[kCapacity] = {};
};

// Lets functions take an optional Diagnostic *why without null checks everywhere.
inline Status fail(Diagnostic *why, Status s, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
inline Status fail(Diagnostic *why, Status s, const char *fmt, ...)
{
	if (!why)
		return s;
	char buf[Diagnostic::kCapacity];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(buf, sizeof(buf), fmt, ap);
	va_end(ap);
	return why->fail(s, "%s", buf);
}

} // namespace pirouette::image
