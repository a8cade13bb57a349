// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <utility>

namespace pirouette {

// Result of a call on the hot path or a device: 0 on success, or a negative
// errno with a short static message naming what failed. No allocation, no
// exceptions; the message must point to static storage (string literal).
// [[nodiscard]]: dropping a returned Status (or Result) is a compile error
// under -Werror; where ignoring it is right, say so with (void).
class [[nodiscard]] Status
{
public:
	constexpr Status() = default;
	static constexpr Status ok() { return Status(); }
	static constexpr Status error(int negErrno, const char *what)
	{
		return Status(negErrno < 0 ? negErrno : -negErrno, what);
	}

	constexpr bool isOk() const { return code_ == 0; }
	constexpr explicit operator bool() const { return isOk(); }
	constexpr int code() const { return code_; }
	constexpr const char *message() const { return what_ ? what_ : (code_ ? "error" : "ok"); }

private:
	constexpr Status(int code, const char *what) : code_(code), what_(what) {}
	int code_ = 0;
	const char *what_ = nullptr;
};

// A value or a Status. T must be cheap to move; used where a function makes
// one thing (e.g. an opened device) and can fail.
template<typename T>
class [[nodiscard]] Result
{
public:
	Result(T value) : value_(std::move(value)) {}
	Result(Status status) : status_(status) {}

	bool isOk() const { return status_.isOk(); }
	explicit operator bool() const { return isOk(); }
	const Status &status() const { return status_; }
	T &value() { return value_; }
	const T &value() const { return value_; }
	T &operator*() { return value_; }
	T *operator->() { return &value_; }

private:
	T value_{};
	Status status_;
};

} // namespace pirouette
