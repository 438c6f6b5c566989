// Internal: the two vendor backends behind palpate::dds::Participant.
#pragma once

#include <palpate/dds/participant.hpp>

namespace palpate::dds::detail {

std::shared_ptr<Participant> make_fastdds_participant(const ParticipantOptions& options);
std::shared_ptr<Participant> make_cyclone_participant(const ParticipantOptions& options);

/// Vendor name from the two first bytes of a GUID prefix.
std::string vendor_name(uint8_t b0, uint8_t b1);
std::string guid_hex(const uint8_t* bytes16);

}  // namespace palpate::dds::detail
