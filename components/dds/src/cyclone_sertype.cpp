#include "cyclone_sertype.hpp"

#include <palpate/dds/participant.hpp>

// q_radmin.h describes the receive buffers (nn_rdata fragment chains) from_ser walks.
#include <dds/ddsi/q_radmin.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

namespace palpate::dds::detail {
namespace {

struct CycloneSertype {
  ddsi_sertype base;
  const TypeSupport* type;
};

const TypeSupport& type_of(const ddsi_sertype* tp) {
  return *reinterpret_cast<const CycloneSertype*>(tp)->type;
}

CycloneSerdata* new_serdata(const ddsi_sertype* type, ddsi_serdata_kind kind, size_t size) {
  void* mem = std::malloc(sizeof(CycloneSerdata) + size);
  if (!mem) return nullptr;
  auto* d = static_cast<CycloneSerdata*>(mem);
  ddsi_serdata_init(&d->base, type, kind);
  // Keyless: every sample is the same instance, so the hash is the type's base hash.
  d->base.hash = type->serdata_basehash;
  d->size = static_cast<uint32_t>(size);
  return d;
}

// ---- serdata ops ----

bool sd_eqkey(const ddsi_serdata*, const ddsi_serdata*) { return true; }

uint32_t sd_get_size(const ddsi_serdata* d) {
  return reinterpret_cast<const CycloneSerdata*>(d)->size;
}

ddsi_serdata* sd_from_ser(const ddsi_sertype* type, ddsi_serdata_kind kind,
                          const nn_rdata* fragchain, size_t size) {
  CycloneSerdata* d = new_serdata(type, kind, size);
  if (!d) return nullptr;
  // Fragments may overlap; copy each byte range once, in order.
  uint32_t off = 0;
  for (const nn_rdata* frag = fragchain; frag != nullptr; frag = frag->nextfrag) {
    if (frag->maxp1 > off && frag->min <= off) {
      const unsigned char* payload = NN_RMSG_PAYLOADOFF(frag->rmsg, NN_RDATA_PAYLOAD_OFF(frag));
      std::memcpy(d->bytes() + off, payload + (off - frag->min), frag->maxp1 - off);
      off = frag->maxp1;
    }
  }
  return &d->base;
}

ddsi_serdata* sd_from_ser_iov(const ddsi_sertype* type, ddsi_serdata_kind kind,
                              ddsrt_msg_iovlen_t niov, const ddsrt_iovec_t* iov, size_t size) {
  CycloneSerdata* d = new_serdata(type, kind, size);
  if (!d) return nullptr;
  size_t off = 0;
  for (ddsrt_msg_iovlen_t i = 0; i < niov && off < size; ++i) {
    const size_t n = std::min(static_cast<size_t>(iov[i].iov_len), size - off);
    std::memcpy(d->bytes() + off, iov[i].iov_base, n);
    off += n;
  }
  return &d->base;
}

ddsi_serdata* sd_from_keyhash(const ddsi_sertype* type, const ddsi_keyhash*) {
  // Keyless topics have one instance: a key-only sample carries no data.
  CycloneSerdata* d = new_serdata(type, SDK_KEY, 0);
  return d ? &d->base : nullptr;
}

ddsi_serdata* sd_from_sample(const ddsi_sertype* type, ddsi_serdata_kind kind, const void* sample) {
  const TypeSupport& ts = type_of(type);
  if (kind == SDK_KEY) {
    CycloneSerdata* d = new_serdata(type, SDK_KEY, 0);
    return d ? &d->base : nullptr;
  }
  const size_t size = ts.serialized_size(sample);
  // Cyclone sends payloads in multiples of 4 bytes; pad here, with zeros, and say how many
  // in the encapsulation options (as Cyclone's own serdata does), so no stale memory goes
  // on the wire and a receiver knows where the data ends.
  const size_t padded = (size + 3) & ~size_t(3);
  CycloneSerdata* d = new_serdata(type, kind, padded);
  if (!d) return nullptr;
  size_t length = 0;
  if (!ts.serialize(sample, d->bytes(), size, &length)) {
    std::free(d);
    return nullptr;
  }
  const size_t pad = ((length + 3) & ~size_t(3)) - length;
  std::memset(d->bytes() + length, 0, pad);
  d->bytes()[3] = static_cast<uint8_t>(pad);  // options (big-endian u16 at bytes 2–3)
  d->size = static_cast<uint32_t>(length + pad);
  return &d->base;
}

void sd_to_ser(const ddsi_serdata* d, size_t off, size_t sz, void* buf) {
  std::memcpy(buf, reinterpret_cast<const CycloneSerdata*>(d)->bytes() + off, sz);
}

ddsi_serdata* sd_to_ser_ref(const ddsi_serdata* d, size_t off, size_t sz, ddsrt_iovec_t* ref) {
  ref->iov_base = const_cast<uint8_t*>(reinterpret_cast<const CycloneSerdata*>(d)->bytes() + off);
  ref->iov_len = static_cast<ddsrt_iov_len_t>(sz);
  return ddsi_serdata_ref(d);
}

void sd_to_ser_unref(ddsi_serdata* d, const ddsrt_iovec_t*) { ddsi_serdata_unref(d); }

bool sd_to_sample(const ddsi_serdata* d, void* sample, void**, void*) {
  if (d->kind != SDK_DATA) return true;
  const auto* s = reinterpret_cast<const CycloneSerdata*>(d);
  return type_of(d->type).deserialize(s->bytes(), s->size, sample);
}

ddsi_serdata* sd_to_untyped(const ddsi_serdata* d) {
  // "Untyped" serdata are key-only and have no type; keyless means no content at all.
  CycloneSerdata* u = new_serdata(d->type, SDK_KEY, 0);
  if (!u) return nullptr;
  u->base.type = nullptr;
  return &u->base;
}

bool sd_untyped_to_sample(const ddsi_sertype*, const ddsi_serdata*, void*, void**, void*) {
  return true;
}

void sd_free(ddsi_serdata* d) {
  const bool huge = reinterpret_cast<CycloneSerdata*>(d)->size > (1u << 20);
  std::free(reinterpret_cast<CycloneSerdata*>(d));
  // A hostile 8–24 MB sample's copy, freed into a heap that keeps freed blocks.
  if (huge) palpate::dds::detail::release_freed_memory_soon();
}

size_t sd_print(const ddsi_sertype* type, const ddsi_serdata* d, char* buf, size_t size) {
  return static_cast<size_t>(std::snprintf(buf, size, "%s (%u bytes)", type_of(type).dds_name,
                                           reinterpret_cast<const CycloneSerdata*>(d)->size));
}

void sd_get_keyhash(const ddsi_serdata*, ddsi_keyhash* buf, bool) {
  std::memset(buf->value, 0, sizeof buf->value);
}

const ddsi_serdata_ops serdata_ops = {
    &sd_eqkey,
    &sd_get_size,
    &sd_from_ser,
    &sd_from_ser_iov,
    &sd_from_keyhash,
    &sd_from_sample,
    &sd_to_ser,
    &sd_to_ser_ref,
    &sd_to_ser_unref,
    &sd_to_sample,
    &sd_to_untyped,
    &sd_untyped_to_sample,
    &sd_free,
    &sd_print,
    &sd_get_keyhash,
#ifdef DDS_HAS_SHM
    nullptr,  // iceoryx shared memory is not used
    nullptr,
#endif
};

// ---- sertype ops ----

void st_free(ddsi_sertype* tp) {
  ddsi_sertype_fini(tp);
  delete reinterpret_cast<CycloneSertype*>(tp);
}

// Sample arrays, used only if someone reads with Cyclone-allocated buffers (palpate does
// not: it takes serdata). Contiguous arrays of sample_size, as Cyclone expects.
void st_zero_samples(const ddsi_sertype* tp, void* samples, size_t count) {
  const TypeSupport& ts = type_of(tp);
  auto* p = static_cast<char*>(samples);
  for (size_t i = 0; i < count; ++i) {
    ts.destruct(p + i * ts.sample_size);
    ts.construct(p + i * ts.sample_size);
  }
}

void st_realloc_samples(void** ptrs, const ddsi_sertype* tp, void* old, size_t oldcount, size_t count) {
  const TypeSupport& ts = type_of(tp);
  auto* fresh = static_cast<char*>(::operator new(count * ts.sample_size, std::align_val_t(ts.sample_align)));
  auto* prev = static_cast<char*>(old);
  for (size_t i = 0; i < count; ++i) {
    ts.construct(fresh + i * ts.sample_size);
  }
  if (prev) {
    for (size_t i = 0; i < oldcount; ++i) ts.destruct(prev + i * ts.sample_size);
    ::operator delete(prev, std::align_val_t(ts.sample_align));
  }
  for (size_t i = 0; i < count; ++i) ptrs[i] = fresh + i * ts.sample_size;
}

void st_free_samples(const ddsi_sertype* tp, void** ptrs, size_t count, dds_free_op_t op) {
  const TypeSupport& ts = type_of(tp);
  if (count == 0 || ptrs[0] == nullptr) return;
  if (op & DDS_FREE_CONTENTS_BIT) {
    for (size_t i = 0; i < count; ++i) {
      ts.destruct(ptrs[i]);
      ts.construct(ptrs[i]);
    }
  }
  if (op & DDS_FREE_ALL_BIT) {
    for (size_t i = 0; i < count; ++i) ts.destruct(ptrs[i]);
    ::operator delete(ptrs[0], std::align_val_t(ts.sample_align));
  }
}

bool st_equal(const ddsi_sertype* a, const ddsi_sertype* b) {
  return std::strcmp(type_of(a).dds_name, type_of(b).dds_name) == 0;
}

uint32_t st_hash(const ddsi_sertype* tp) {
  uint32_t h = 2166136261u;  // FNV-1a over the type name
  for (const char* c = type_of(tp).dds_name; *c; ++c) h = (h ^ static_cast<uint8_t>(*c)) * 16777619u;
  return h;
}

size_t st_get_serialized_size(const ddsi_sertype* tp, const void* sample) {
  return type_of(tp).serialized_size(sample);
}

bool st_serialize_into(const ddsi_sertype* tp, const void* sample, void* dst, size_t dst_size) {
  size_t length = 0;
  return type_of(tp).serialize(sample, static_cast<uint8_t*>(dst), dst_size, &length);
}

const ddsi_sertype_ops sertype_ops = {
    ddsi_sertype_v0,
    nullptr,
    &st_free,
    &st_zero_samples,
    &st_realloc_samples,
    &st_free_samples,
    &st_equal,
    &st_hash,
    nullptr,  // type_id: no XTypes type information; peers match on the type name
    nullptr,  // type_map
    nullptr,  // type_info
    nullptr,  // derive_sertype
    &st_get_serialized_size,
    &st_serialize_into,
};

}  // namespace

ddsi_sertype* make_cyclone_sertype(const TypeSupport& type) {
  auto* st = new CycloneSertype();
  st->type = &type;
  ddsi_sertype_init(&st->base, type.dds_name, &sertype_ops, &serdata_ops, true);
  st->base.allowed_data_representation = DDS_DATA_REPRESENTATION_FLAG_XCDR1;
  return &st->base;
}

}  // namespace palpate::dds::detail
