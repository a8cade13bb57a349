// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace pirouette::socketcan::test {

// A minimal DBC reader (BO_ / SG_ lines, Intel and Motorola byte order,
// signed/unsigned, factor/offset, BA_ attribute values of the network and
// of messages), written from the DBC format description
// and deliberately independent of the encoder: it knows the file, not the
// encoder's constants.
struct DbcSignal {
	std::string name;
	unsigned start = 0, length = 0;
	bool intel = true, isSigned = false;
	double factor = 1, offset = 0, min = 0, max = 0;
	std::string unit;
};

struct DbcMessage {
	uint32_t id = 0;
	std::string name;
	unsigned dlc = 0;
	std::vector<DbcSignal> signals;
	std::map<std::string, std::string> attributes; // BA_ "Name" BO_ <id> value; (e.g. GenMsgCycleTime)
};

class Dbc
{
public:
	// Throws std::runtime_error naming the line on a malformed file.
	static Dbc load(const std::string &path);
	const DbcMessage *byId(uint32_t id) const;
	const std::map<uint32_t, DbcMessage> &messages() const { return messages_; }
	// Network attributes (BA_ "Name" value;), e.g. Baudrate, with the quotes
	// of a string value removed.
	const std::map<std::string, std::string> &attributes() const { return attributes_; }
	// Decodes every signal of a frame into physical values.
	std::map<std::string, double> decode(uint32_t id, const uint8_t *data, unsigned len) const;

private:
	std::map<uint32_t, DbcMessage> messages_;
	std::map<std::string, std::string> attributes_;
};

} // namespace pirouette::socketcan::test
