// SPDX-License-Identifier: Apache-2.0
#include "dbc_reader.h"

#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace pirouette::socketcan::test {

Dbc Dbc::load(const std::string &path)
{
	std::ifstream in(path);
	if (!in)
		throw std::runtime_error(path + ": cannot open");
	static const std::regex bo(R"(^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+\w+\s*$)");
	static const std::regex sg(
		R"(^\s+SG_\s+(\w+)\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*\(([^,]+),([^)]+)\)\s*\[([^|]+)\|([^\]]+)\]\s*"([^"]*)\"\s+.*$)");
	// BA_ "Name" value;  or  BA_ "Name" BO_ <id> value;  (signal and node
	// attributes are not used by this DBC and are refused).
	static const std::regex ba(R"re(^BA_\s+"(\w+)"\s+(?:BO_\s+(\d+)\s+)?("[^"]*"|[-+.\w]+)\s*;\s*$)re");
	Dbc dbc;
	DbcMessage *cur = nullptr;
	std::string line;
	int lineNo = 0;
	while (std::getline(in, line)) {
		++lineNo;
		std::smatch m;
		if (line.rfind("BO_ ", 0) == 0) {
			if (!std::regex_match(line, m, bo))
				throw std::runtime_error(path + ":" + std::to_string(lineNo) + ": bad BO_ line");
			DbcMessage msg;
			msg.id = static_cast<uint32_t>(std::stoul(m[1]));
			msg.name = m[2];
			msg.dlc = static_cast<unsigned>(std::stoul(m[3]));
			cur = &(dbc.messages_[msg.id] = msg);
		} else if (line.find("SG_ ") != std::string::npos && line.rfind("CM_", 0) != 0) {
			if (!cur || !std::regex_match(line, m, sg))
				throw std::runtime_error(path + ":" + std::to_string(lineNo) + ": bad SG_ line");
			DbcSignal s;
			s.name = m[1];
			s.start = static_cast<unsigned>(std::stoul(m[2]));
			s.length = static_cast<unsigned>(std::stoul(m[3]));
			s.intel = m[4] == "1";
			s.isSigned = m[5] == "-";
			s.factor = std::stod(m[6]);
			s.offset = std::stod(m[7]);
			s.min = std::stod(m[8]);
			s.max = std::stod(m[9]);
			s.unit = m[10];
			cur->signals.push_back(s);
		} else if (line.rfind("BA_ ", 0) == 0) {
			if (!std::regex_match(line, m, ba))
				throw std::runtime_error(path + ":" + std::to_string(lineNo) + ": bad BA_ line");
			std::string v = m[3];
			if (v.size() >= 2 && v.front() == '"')
				v = v.substr(1, v.size() - 2);
			if (m[2].matched) {
				auto it = dbc.messages_.find(static_cast<uint32_t>(std::stoul(m[2])));
				if (it == dbc.messages_.end())
					throw std::runtime_error(path + ":" + std::to_string(lineNo) +
								 ": BA_ for an unknown message");
				it->second.attributes[m[1]] = v;
			} else {
				dbc.attributes_[m[1]] = v;
			}
		} else if (line.empty()) {
			cur = nullptr;
		}
	}
	return dbc;
}

const DbcMessage *Dbc::byId(uint32_t id) const
{
	auto it = messages_.find(id);
	return it == messages_.end() ? nullptr : &it->second;
}

std::map<std::string, double> Dbc::decode(uint32_t id, const uint8_t *data, unsigned len) const
{
	const DbcMessage *msg = byId(id);
	if (!msg)
		throw std::runtime_error("no message " + std::to_string(id) + " in the DBC");
	std::map<std::string, double> out;
	for (const DbcSignal &s : msg->signals) {
		uint64_t raw = 0;
		if (s.intel) {
			for (unsigned i = 0; i < s.length; ++i) {
				unsigned pos = s.start + i;
				if (pos / 8 >= len)
					throw std::runtime_error(s.name + ": beyond the frame");
				raw |= static_cast<uint64_t>((data[pos / 8] >> (pos % 8)) & 1u) << i;
			}
		} else {
			// Motorola: start is the MSB; walk bits towards the LSB.
			unsigned pos = s.start;
			for (unsigned i = 0; i < s.length; ++i) {
				raw = (raw << 1) | ((data[pos / 8] >> (pos % 8)) & 1u);
				if (pos % 8 == 0)
					pos += 15;
				else
					--pos;
			}
		}
		double v;
		if (s.isSigned && s.length < 64 && (raw >> (s.length - 1)) & 1u)
			v = static_cast<double>(static_cast<int64_t>(raw) - (int64_t{ 1 } << s.length));
		else
			v = static_cast<double>(raw);
		out[s.name] = v * s.factor + s.offset;
	}
	return out;
}

} // namespace pirouette::socketcan::test
