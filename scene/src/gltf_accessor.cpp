// Typed reads of accessor data: strides, matrix column padding, normalised integers and sparse
// substitution, all range-checked (validate_model() checked the declarations; the reads check
// again per accessor so a missed case can only fail, never read out of bounds).
#include "gltf_internal.hpp"

#include <algorithm>
#include <cstring>

namespace cullkit::gltf_detail {

std::uint32_t component_size(int component_type) noexcept {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;  // INT (5124) and DOUBLE are not glTF 2.0 accessor types
  }
}

std::uint32_t component_count(int type) noexcept {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
    case TINYGLTF_TYPE_MAT2:
      return 4;
    case TINYGLTF_TYPE_MAT3:
      return 9;
    case TINYGLTF_TYPE_MAT4:
      return 16;
    default:
      return 0;
  }
}

namespace {

/// Rows of a matrix type (0 for non-matrices).
std::uint32_t matrix_rows(int type) noexcept {
  switch (type) {
    case TINYGLTF_TYPE_MAT2:
      return 2;
    case TINYGLTF_TYPE_MAT3:
      return 3;
    case TINYGLTF_TYPE_MAT4:
      return 4;
    default:
      return 0;
  }
}

/// Byte offset of component c inside an element (matrix columns start on 4-byte boundaries).
std::uint32_t component_offset(int component_type, int type, std::uint32_t c) noexcept {
  const std::uint32_t size = component_size(component_type);
  const std::uint32_t rows = matrix_rows(type);
  if (rows == 0) return c * size;
  const std::uint32_t column_bytes = (rows * size + 3) / 4 * 4;
  return (c / rows) * column_bytes + (c % rows) * size;
}

/// One component as a double, normalised per glTF 2.0 section 3.11 when `normalized`.
double read_component(const unsigned char* p, int component_type, bool normalized) noexcept {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      std::int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      std::uint8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? v / 255.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? v / 4294967295.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default:
      return 0.0;
  }
}

std::uint32_t read_index(const unsigned char* p, int component_type) noexcept {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

}  // namespace

std::uint32_t element_size(int component_type, int type) noexcept {
  const std::uint32_t n = component_count(type);
  if (n == 0 || component_size(component_type) == 0) return 0;
  const std::uint32_t rows = matrix_rows(type);
  if (rows == 0) return n * component_size(component_type);
  return rows * ((rows * component_size(component_type) + 3) / 4 * 4);
}

template <typename Out, typename Convert>
std::vector<Out> AccessorReader::read(int index, const std::string& path, Convert convert) const {
  const std::string apath = json_path("accessors", static_cast<std::size_t>(index));
  if (index < 0 || static_cast<std::size_t>(index) >= model_.accessors.size()) {
    ctx_.fail(path, "accessor " + std::to_string(index) + " does not exist");
  }
  if (const std::string* why = doc_.unreadable(index)) ctx_.fail(path, apath + " cannot be read: " + *why);
  const tinygltf::Accessor& a = model_.accessors[static_cast<std::size_t>(index)];
  const std::uint32_t comps = component_count(a.type);
  const std::uint32_t esize = element_size(a.componentType, a.type);
  if (comps == 0 || esize == 0) ctx_.fail(path, apath + " unknown accessor type or component type");
  // Budget before allocating: count * comps values, bounded by the scene's triangle limit.
  const std::uint64_t values = static_cast<std::uint64_t>(a.count) * comps;
  const std::uint64_t budget = ctx_.options.max_triangles * 12ull;
  if (a.count > (1ull << 32) || values > budget) {
    ctx_.fail(path, apath + " count " + std::to_string(a.count) + " exceeds the loader's limit");
  }
  ctx_.charge(values * sizeof(Out), path, "reading " + apath + " (count " + std::to_string(a.count) + ")");
  std::vector<Out> out(static_cast<std::size_t>(values), Out{});

  const auto buffer_bytes = [&](int view_index, const std::string& where) -> std::span<const unsigned char> {
    if (view_index < 0 || static_cast<std::size_t>(view_index) >= model_.bufferViews.size()) {
      ctx_.fail(path, where + ": bufferView " + std::to_string(view_index) + " does not exist");
    }
    const tinygltf::BufferView& view = model_.bufferViews[static_cast<std::size_t>(view_index)];
    const auto b = static_cast<std::size_t>(view.buffer);
    if (view.buffer < 0 || b >= model_.buffers.size()) ctx_.fail(path, where + ": buffer does not exist");
    if (b < doc_.buffer_missing.size() && doc_.buffer_missing[b]) {
      ctx_.fail(path, where + ": reads " + json_path("buffers", b) + ", which has no uri and hence no data");
    }
    const std::vector<unsigned char>& data = model_.buffers[b].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset) {
      ctx_.fail(path,
                json_path("bufferViews", static_cast<std::size_t>(view_index)) + " range exceeds its buffer");
    }
    return std::span<const unsigned char>(data).subspan(view.byteOffset, view.byteLength);
  };

  if (a.bufferView >= 0 && a.count > 0) {
    const auto bytes = buffer_bytes(a.bufferView, apath + ".bufferView");
    const int declared_stride = model_.bufferViews[static_cast<std::size_t>(a.bufferView)].byteStride;
    const std::uint64_t stride = declared_stride > 0 ? static_cast<std::uint64_t>(declared_stride) : esize;
    const std::uint64_t needed = a.byteOffset + stride * (a.count - 1) + esize;  // no overflow: count < 2^32
    if (a.byteOffset > bytes.size() || needed > bytes.size())
      ctx_.fail(path, apath + " data runs past its bufferView");
    for (std::size_t i = 0; i < a.count; ++i) {
      const unsigned char* element = bytes.data() + a.byteOffset + i * stride;
      for (std::uint32_t c = 0; c < comps; ++c) {
        out[i * comps + c] = convert(element + component_offset(a.componentType, a.type, c), a);
      }
    }
  }
  if (a.sparse.isSparse) {
    const std::string spath = apath + ".sparse";
    const auto sparse_count = static_cast<std::uint64_t>(a.sparse.count);
    if (a.sparse.count < 1 || sparse_count > a.count)
      ctx_.fail(path, spath + ".count: outside [1, accessor count]");
    const std::uint32_t isize = component_size(a.sparse.indices.componentType);
    const int itype = a.sparse.indices.componentType;
    if (itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      ctx_.fail(path, spath + ".indices.componentType: must be an unsigned integer type");
    }
    const auto ibytes = buffer_bytes(a.sparse.indices.bufferView, spath + ".indices.bufferView");
    const auto vbytes = buffer_bytes(a.sparse.values.bufferView, spath + ".values.bufferView");
    const auto ioff = static_cast<std::uint64_t>(a.sparse.indices.byteOffset);
    const auto voff = static_cast<std::uint64_t>(a.sparse.values.byteOffset);
    if (ioff > ibytes.size() || sparse_count * isize > ibytes.size() - ioff) {
      ctx_.fail(path, spath + ".indices: indices run past their bufferView");
    }
    if (voff > vbytes.size() || sparse_count * esize > vbytes.size() - voff) {
      ctx_.fail(path, spath + ".values: values run past their bufferView");
    }
    std::uint64_t previous = 0;
    for (std::size_t k = 0; k < sparse_count; ++k) {
      const std::uint32_t target = read_index(ibytes.data() + ioff + k * isize, itype);
      if (target >= a.count)
        ctx_.fail(path, spath + ".indices: index " + std::to_string(target) + " >= count");
      if (k > 0 && target <= previous)
        ctx_.fail(path, spath + ".indices: indices are not strictly increasing");
      previous = target;
      const unsigned char* element = vbytes.data() + voff + k * esize;
      for (std::uint32_t c = 0; c < comps; ++c) {
        out[target * comps + c] = convert(element + component_offset(a.componentType, a.type, c), a);
      }
    }
  }
  return out;
}

std::vector<float> AccessorReader::read_floats(int index, std::uint32_t components,
                                               const std::string& path) const {
  const auto& a = model_.accessors.at(static_cast<std::size_t>(index));
  if (component_count(a.type) != components) {
    ctx_.fail(path, "expected an accessor of " + std::to_string(components) + " components");
  }
  return read<float>(index, path, [](const unsigned char* p, const tinygltf::Accessor& acc) {
    return static_cast<float>(read_component(p, acc.componentType, acc.normalized));
  });
}

std::vector<std::uint32_t> AccessorReader::read_uints(int index, const std::string& path) const {
  const auto& a = model_.accessors.at(static_cast<std::size_t>(index));
  if (a.type != TINYGLTF_TYPE_SCALAR) ctx_.fail(path, "index accessor must be SCALAR");
  if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
    ctx_.fail(path, "index accessor must have an unsigned integer component type");
  }
  return read<std::uint32_t>(index, path, [](const unsigned char* p, const tinygltf::Accessor& acc) {
    return read_index(p, acc.componentType);
  });
}

std::vector<double> AccessorReader::read_raw(int index, const std::string& path) const {
  return read<double>(index, path, [](const unsigned char* p, const tinygltf::Accessor& acc) {
    return read_component(p, acc.componentType, false);
  });
}

std::vector<std::uint32_t> AccessorReader::read_integer_components(int index, const std::string& path) const {
  const auto& a = model_.accessors.at(static_cast<std::size_t>(index));
  if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
    ctx_.fail(path, "expected UNSIGNED_BYTE or UNSIGNED_SHORT components");
  }
  return read<std::uint32_t>(index, path, [](const unsigned char* p, const tinygltf::Accessor& acc) {
    return read_index(p, acc.componentType);
  });
}

}  // namespace cullkit::gltf_detail
