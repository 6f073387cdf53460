// The XDMF sidecar of an H5MD trajectory (include/vibrodem/io/xdmf.hpp, docs/visualise.md).
//
// Layout (XDMF 3; F frames, N disks, k the frame):
//   Domain
//     Grid "box" (Temporal collection): per frame a closed Polyline of the box's four corners
//       (inline: eight numbers) with box_offset and box_edges as grid (field) data, HyperSlabs
//       of /particles/all/box/{offset,edges}/value
//     Grid "disks" (Temporal collection): per frame a Uniform grid, Time = the frame's time,
//       Topology Polyvertex (N cells of one point; connectivity = the frame's ids),
//       Geometry XY = HyperSlab [k, 0:N, 0:2] of /particles/all/position/value (z = 0),
//       Attributes (Node): radius, velocity (2 components), spin, id, species, mass, tracer.
// The disks collection comes last: meshio's time-series reader takes the last collection.
#include "vibrodem/io/xdmf.hpp"

#include <cstdio>
#include <filesystem>
#include <string>

#include "vibrodem/io/output_path.hpp"

namespace vibrodem {

namespace {

constexpr char kFrames = '\x01';  // where a block's dataset dimensions hold F

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

struct Type {
  const char* number;
  const char* precision;
};
constexpr Type kFloat64{"Float", "8"};
constexpr Type kInt32{"Int", "4"};
constexpr Type kUInt8{"UInt", "1"};

std::string hdf_item(const std::string& dims, Type t, const std::string& h5, const std::string& dataset) {
  return std::string("<DataItem Dimensions=\"") + dims + "\" NumberType=\"" + t.number +
         "\" Precision=\"" + t.precision + "\" Format=\"HDF\">" + h5 + ":" + dataset + "</DataItem>";
}

// Row k of a series' value dataset [F][row...], as an array of shape `shape`.
std::string frame_slab(std::size_t k, const std::string& row, std::size_t rank_of_row,
                       const std::string& shape, Type t, const std::string& h5, const std::string& dataset,
                       const std::string& indent) {
  std::string start = std::to_string(k), stride = "1", count = "1";
  for (std::size_t d = 0; d < rank_of_row; ++d) {
    start += " 0";
    stride += " 1";
  }
  count += " " + row;
  return indent + "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" + shape + "\" Type=\"HyperSlab\" NumberType=\"" +
         t.number + "\" Precision=\"" + t.precision + "\">\n" + indent + " <DataItem Dimensions=\"3 " +
         std::to_string(rank_of_row + 1) + "\" NumberType=\"Int\" Precision=\"4\" Format=\"XML\">" +
         start + " " + stride + " " + count + "</DataItem>\n" + indent + " " +
         hdf_item(std::string(1, kFrames) + " " + row, t, h5, dataset) + "\n" + indent + "</DataItem>\n";
}

std::string attribute(const std::string& name, const char* type, const char* center, const std::string& item) {
  return std::string("    <Attribute Name=\"") + name + "\" AttributeType=\"" + type + "\" Center=\"" + center +
         "\">\n" + item + "    </Attribute>\n";
}

}  // namespace

std::string xdmf_sidecar_path(const std::string& h5md_path) {
  std::filesystem::path p(h5md_path);
  if (p.extension() == ".xdmf" || !p.has_extension()) return h5md_path + ".xdmf";
  p.replace_extension(".xdmf");
  return p.string();
}

XdmfSidecar::XdmfSidecar(const std::string& h5md_path, std::size_t disks, const std::string& xdmf_path)
    : h5_name_(escape(std::filesystem::path(h5md_path).filename().string())),
      xdmf_path_(xdmf_path.empty() ? xdmf_sidecar_path(h5md_path) : xdmf_path),
      n_(disks) {}

void XdmfSidecar::add(const FrameHeader& f) {
  const std::size_t k = blocks_.size();
  const std::string n = std::to_string(n_);
  const std::string& h5 = h5_name_;
  const std::string in = "     ";
  const std::string time = "    <Time Value=\"" + num(f.time) + "\"/>\n" +
                           "    <Information Name=\"step\" Value=\"" + std::to_string(f.step) + "\"/>\n";
  const std::string frame_name = "frame " + std::to_string(k);

  std::string b;
  b.reserve(4096);
  b += "   <Grid Name=\"" + frame_name + "\" GridType=\"Uniform\">\n" + time;
  b += "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + n + "\" NodesPerElement=\"1\">\n";
  b += frame_slab(k, n, 1, n + " 1", kInt32, h5, "/particles/all/id/value", in);
  b += "    </Topology>\n    <Geometry GeometryType=\"XY\">\n";
  b += frame_slab(k, n + " 2", 2, n + " 2", kFloat64, h5, "/particles/all/position/value", in);
  b += "    </Geometry>\n";
  const auto fixed = [&](const char* name, Type t) {
    return in + hdf_item(n, t, h5, std::string("/particles/all/") + name) + "\n";
  };
  b += attribute("radius", "Scalar", "Node", fixed("radius", kFloat64));
  b += attribute("velocity", "Vector", "Node",
                 frame_slab(k, n + " 2", 2, n + " 2", kFloat64, h5, "/particles/all/velocity/value", in));
  b += attribute("spin", "Scalar", "Node",
                 frame_slab(k, n, 1, n, kFloat64, h5, "/particles/all/angular_velocity/value", in));
  b += attribute("id", "Scalar", "Node", frame_slab(k, n, 1, n, kInt32, h5, "/particles/all/id/value", in));
  b += attribute("species", "Scalar", "Node", fixed("species", kInt32));
  b += attribute("mass", "Scalar", "Node", fixed("mass", kFloat64));
  b += attribute("tracer", "Scalar", "Node", fixed("tracer", kUInt8));
  b += "   </Grid>\n";
  blocks_.push_back(std::move(b));

  const double x0 = f.box_offset[0], z0 = f.box_offset[1];
  const double x1 = x0 + f.box_edges[0], z1 = z0 + f.box_edges[1];
  std::string box;
  box += "   <Grid Name=\"box " + std::to_string(k) + "\" GridType=\"Uniform\">\n" + time;
  box += "    <Topology TopologyType=\"Polyline\" NumberOfElements=\"1\" NodesPerElement=\"5\">\n"
         "     <DataItem Dimensions=\"1 5\" NumberType=\"Int\" Precision=\"4\" Format=\"XML\">0 1 2 3 0</DataItem>\n"
         "    </Topology>\n    <Geometry GeometryType=\"XY\">\n"
         "     <DataItem Dimensions=\"4 2\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">" +
         num(x0) + " " + num(z0) + " " + num(x1) + " " + num(z0) + " " + num(x1) + " " + num(z1) + " " +
         num(x0) + " " + num(z1) + "</DataItem>\n    </Geometry>\n";
  box += attribute("box_offset", "Vector", "Grid",
                   frame_slab(k, "2", 1, "1 2", kFloat64, h5, "/particles/all/box/offset/value", in));
  box += attribute("box_edges", "Vector", "Grid",
                   frame_slab(k, "2", 1, "1 2", kFloat64, h5, "/particles/all/box/edges/value", in));
  box += "   </Grid>\n";
  box_blocks_.push_back(std::move(box));
}

void XdmfSidecar::assign(const std::vector<FrameHeader>& frames) {
  blocks_.clear();
  box_blocks_.clear();
  for (const FrameHeader& f : frames) add(f);
}

std::string XdmfSidecar::text() const {
  const std::string frames = std::to_string(blocks_.size());
  std::size_t size = 1024;
  for (const auto& b : blocks_) size += b.size() + 32;
  for (const auto& b : box_blocks_) size += b.size() + 16;
  std::string out;
  out.reserve(size);
  const auto put = [&](const std::string& block) {
    std::size_t from = 0;
    for (std::size_t at = block.find(kFrames); at != std::string::npos; at = block.find(kFrames, from)) {
      out.append(block, from, at - from);
      out += frames;
      from = at + 1;
    }
    out.append(block, from, std::string::npos);
  };
  out += "<?xml version=\"1.0\" ?>\n"
         "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
         "<!-- vibrodem: the trajectory " + h5_name_ + " (" + frames + " frames, " + std::to_string(n_) +
         " disks) for ParaView; positions (x, z) are drawn as (x, y, 0). docs/visualise.md -->\n"
         "<Xdmf Version=\"3.0\">\n <Domain>\n";
  out += "  <Grid Name=\"box\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& b : box_blocks_) put(b);
  out += "  </Grid>\n  <Grid Name=\"disks\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& b : blocks_) put(b);
  out += "  </Grid>\n </Domain>\n</Xdmf>\n";
  return out;
}

void XdmfSidecar::write() const { io::write_text_atomically(xdmf_path_, text(), false); }

}  // namespace vibrodem
