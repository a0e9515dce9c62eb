// Reflection of SPIR-V modules (as zeux/niagara's shaders.cpp does it): which descriptor each
// binding is and how large the push constant block is, read from the words themselves.
#include "vk.h"
#include "error.h"

#include <fmt/core.h>
#include <algorithm>
#include <fstream>

namespace slc {

namespace {
// The few enumerants of the SPIR-V specification (unified1/spirv.h) that the layouts need.
enum Op : uint32_t {
  OpEntryPoint = 15,
  OpTypeInt = 21,
  OpTypeFloat = 22,
  OpTypeVector = 23,
  OpTypeMatrix = 24,
  OpTypeImage = 25,
  OpTypeSampler = 26,
  OpTypeSampledImage = 27,
  OpTypeArray = 28,
  OpTypeRuntimeArray = 29,
  OpTypeStruct = 30,
  OpTypePointer = 32,
  OpConstant = 43,
  OpVariable = 59,
  OpDecorate = 71,
  OpMemberDecorate = 72,
};
enum Decoration : uint32_t { BufferBlock = 3, ArrayStride = 6, Binding = 33, DescriptorSet = 34, Offset = 35 };
enum StorageClass : uint32_t { UniformConstant = 0, Uniform = 2, PushConstant = 9, StorageBuffer = 12 };
enum ExecutionModel : uint32_t { Vertex = 0, Geometry = 3, Fragment = 4, GLCompute = 5 };
constexpr uint32_t kMagic = 0x07230203;

struct Id {
  uint32_t opcode = 0;
  uint32_t type = 0;           // pointer, variable, constant: the type's id; vector, array: the element's
  uint32_t storage_class = 0;  // pointer, variable
  uint32_t count = 0;          // vector, matrix: components or columns; array: the length's id; int, float: bits
  uint32_t binding = UINT32_MAX, set = UINT32_MAX;
  uint32_t value = 0;    // 32-bit constant
  uint32_t sampled = 0;  // image: 1 sampled, 2 storage
  uint32_t stride = 0;   // array: ArrayStride
  bool buffer_block = false;
  std::vector<uint32_t> members, offsets;  // struct: member types and their byte offsets
};

VkShaderStageFlagBits stage_of(uint32_t model, const std::string& name) {
  switch (model) {
    case Vertex:
      return VK_SHADER_STAGE_VERTEX_BIT;
    case Geometry:
      return VK_SHADER_STAGE_GEOMETRY_BIT;
    case Fragment:
      return VK_SHADER_STAGE_FRAGMENT_BIT;
    case GLCompute:
      return VK_SHADER_STAGE_COMPUTE_BIT;
  }
  throw Error(fmt::format("{}: SPIR-V execution model {} is not supported", name, model));
}

// Bytes a value of type ID takes in a block: up to the end of its last member for a struct (the
// push constant block's size, which is what the shader reads).
uint32_t size_of(const std::vector<Id>& ids, uint32_t id, const std::string& name) {
  const Id& t = ids[id];
  switch (t.opcode) {
    case OpTypeInt:
    case OpTypeFloat:
      return t.count / 8;
    case OpTypeVector:
      return t.count * size_of(ids, t.type, name);
    case OpTypeMatrix:  // of vec4 columns, as every push constant block has them
      return t.count * 16;
    case OpTypeArray:
      return ids[t.count].value * t.stride;
    case OpTypeStruct: {
      if (t.offsets.size() < t.members.size())
        throw Error(fmt::format("{}: push constant struct without member offsets", name));
      uint32_t end = 0;
      for (size_t m = 0; m < t.members.size(); ++m)
        end = std::max(end, t.offsets[m] + size_of(ids, t.members[m], name));
      return end;
    }
  }
  throw Error(fmt::format("{}: push constant member of SPIR-V type op {} is not supported", name, t.opcode));
}
}  // namespace

ShaderLayout reflect_spirv(const std::vector<uint32_t>& code, const std::string& name) {
  if (code.size() < 5 || code[0] != kMagic) throw Error(fmt::format("{}: not a SPIR-V module", name));
  std::vector<Id> ids(code[3]);  // the module's id bound
  auto id = [&](uint32_t i) -> Id& {
    if (i >= ids.size()) throw Error(fmt::format("{}: SPIR-V id {} out of bounds", name, i));
    return ids[i];
  };
  ShaderLayout layout;
  bool entry = false;
  for (size_t at = 5; at < code.size();) {
    uint32_t op = code[at] & 0xffff, words = code[at] >> 16;
    if (words == 0 || at + words > code.size()) throw Error(fmt::format("{}: truncated SPIR-V", name));
    const uint32_t* w = &code[at];
    switch (op) {
      case OpEntryPoint:
        if (entry) throw Error(fmt::format("{}: more than one entry point", name));
        layout.stage = stage_of(w[1], name), entry = true;
        break;
      case OpDecorate:
        if (w[2] == Binding) id(w[1]).binding = w[3];
        if (w[2] == DescriptorSet) id(w[1]).set = w[3];
        if (w[2] == ArrayStride) id(w[1]).stride = w[3];
        if (w[2] == BufferBlock) id(w[1]).buffer_block = true;
        break;
      case OpMemberDecorate:
        if (w[3] == Offset) {
          Id& s = id(w[1]);
          if (s.offsets.size() <= w[2]) s.offsets.resize(w[2] + 1);
          s.offsets[w[2]] = w[4];
        }
        break;
      case OpTypeInt:
      case OpTypeFloat:
        id(w[1]).opcode = op, id(w[1]).count = w[2];
        break;
      case OpTypeVector:
      case OpTypeMatrix:
      case OpTypeArray:
        id(w[1]).opcode = op, id(w[1]).type = w[2], id(w[1]).count = w[3];
        break;
      case OpTypeImage:
        id(w[1]).opcode = op, id(w[1]).sampled = w[7];
        break;
      case OpTypeSampler:
      case OpTypeSampledImage:
      case OpTypeRuntimeArray:
        id(w[1]).opcode = op;
        break;
      case OpTypeStruct:
        id(w[1]).opcode = op, id(w[1]).members.assign(w + 2, w + words);
        break;
      case OpTypePointer:
        id(w[1]).opcode = op, id(w[1]).storage_class = w[2], id(w[1]).type = w[3];
        break;
      case OpConstant:
        id(w[2]).opcode = op, id(w[2]).type = w[1], id(w[2]).value = w[3];
        break;
      case OpVariable:
        id(w[2]).opcode = op, id(w[2]).type = w[1], id(w[2]).storage_class = w[3];
        break;
    }
    at += words;
  }
  if (!entry) throw Error(fmt::format("{}: no entry point", name));

  for (const Id& v : ids) {
    if (v.opcode != OpVariable) continue;
    const Id& type = id(id(v.type).type);  // the pointer's pointee
    if (v.storage_class == PushConstant) {
      layout.push_size = size_of(ids, id(v.type).type, name);
      continue;
    }
    bool buffer = v.storage_class == StorageBuffer || (v.storage_class == Uniform && type.buffer_block);
    bool image = v.storage_class == UniformConstant && type.opcode == OpTypeImage && type.sampled == 2;
    if (!buffer && !image && (v.storage_class == Uniform || v.storage_class == UniformConstant))
      throw Error(
          fmt::format("{}: binding {}: only storage buffers and storage images are supported", name, int(v.binding)));
    if (!buffer && !image) continue;  // inputs, outputs, workgroup and private variables
    if (type.opcode == OpTypeArray || type.opcode == OpTypeRuntimeArray)
      throw Error(fmt::format("{}: binding {}: descriptor arrays are not supported", name, int(v.binding)));
    VkDescriptorType kind = image ? VK_DESCRIPTOR_TYPE_STORAGE_IMAGE : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    if (v.set != 0 || v.binding == UINT32_MAX)
      throw Error(fmt::format("{}: a resource outside set 0 (set {}, binding {}): only set 0 is bound", name,
                              int(v.set), int(v.binding)));
    if (v.binding >= 32) throw Error(fmt::format("{}: binding {}: at most 32 bindings", name, v.binding));
    if (layout.bindings.size() <= v.binding) layout.bindings.resize(v.binding + 1, VK_DESCRIPTOR_TYPE_MAX_ENUM);
    if (layout.bindings[v.binding] != VK_DESCRIPTOR_TYPE_MAX_ENUM)
      throw Error(fmt::format("{}: binding {} declared twice", name, v.binding));
    layout.bindings[v.binding] = kind;
  }
  return layout;
}

std::vector<uint32_t> read_spirv(const std::string& name) {
  std::string path = spirv_dir() + "/" + name + ".spv";
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  if (!file) throw Error(fmt::format("{}: SPIR-V not found (was the project built?)", path));
  size_t bytes = size_t(file.tellg());
  if (bytes % 4) throw Error(fmt::format("{}: {} bytes, not whole SPIR-V words", path, bytes));
  std::vector<uint32_t> code(bytes / 4);
  file.seekg(0);
  file.read(reinterpret_cast<char*>(code.data()), std::streamsize(bytes));
  return code;
}

}  // namespace slc
