// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "pirouette/common/status.h"
#include "pirouette/image/diagnostic.h"

namespace pirouette::image {

// A read-only, private mmap of a regular file or a block device (flash
// partition). Move-only; unmaps on destruction.
class Mapping
{
public:
	Mapping() = default;
	~Mapping();
	Mapping(Mapping &&other) noexcept;
	Mapping &operator=(Mapping &&other) noexcept;
	Mapping(const Mapping &) = delete;
	Mapping &operator=(const Mapping &) = delete;

	Status open(const char *path, Diagnostic *why = nullptr);
	void close();

	std::span<const uint8_t> bytes() const { return { static_cast<const uint8_t *>(addr_), size_ }; }
	bool isBlockDevice() const { return blockDevice_; }
	bool isOpen() const { return addr_ != nullptr; }

private:
	void *addr_ = nullptr;
	size_t size_ = 0;
	bool blockDevice_ = false;
};

} // namespace pirouette::image
