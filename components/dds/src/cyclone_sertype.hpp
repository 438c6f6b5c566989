// Internal: a Cyclone DDS sertype/serdata pair over a palpate TypeSupport, so Cyclone topics
// carry the bytes of palpate's (Fast CDR) serializer. This is the route rmw_cyclonedds takes
// with Cyclone 0.10: Debian's Cyclone has only its C API, and a topic made from an idlc
// descriptor exposes no serializer to plug another type system into.
#pragma once

#include <palpate/dds/type_support.hpp>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>

namespace palpate::dds::detail {

/// A serialized sample: encapsulation header + CDR, in one allocation after the struct.
struct CycloneSerdata {
  ddsi_serdata base;
  uint32_t size;
  uint8_t* bytes() { return reinterpret_cast<uint8_t*>(this + 1); }
  const uint8_t* bytes() const { return reinterpret_cast<const uint8_t*>(this + 1); }
};

/// A new sertype for `type`; ownership passes to dds_create_topic_sertype.
ddsi_sertype* make_cyclone_sertype(const TypeSupport& type);

}  // namespace palpate::dds::detail
