// The XDMF sidecar of an H5MD trajectory (FILE.xdmf next to FILE.h5; docs/visualise.md): an
// XML description that lets ParaView (and other XDMF readers) open the trajectory without a
// copy: every frame is a Polyvertex grid whose datasets are HyperSlabs of the H5MD file's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "vibrodem/io/h5md_reader.hpp"

namespace vibrodem {

// FILE.h5 -> FILE.xdmf (any extension replaced; "FILE" -> "FILE.xdmf", "FILE.xdmf" -> "FILE.xdmf.xdmf").
std::string xdmf_sidecar_path(const std::string& h5md_path);

// The sidecar's text, kept up to date frame by frame. The frame blocks are rendered once; only
// the total frame count (the datasets' first dimension) changes between rewrites.
class XdmfSidecar {
 public:
  // h5md_path: the trajectory (the sidecar names its file name, relative to the sidecar's folder);
  // xdmf_path: where the sidecar goes ("" = xdmf_sidecar_path(h5md_path)).
  XdmfSidecar(const std::string& h5md_path, std::size_t disks, const std::string& xdmf_path = "");

  void add(const FrameHeader& frame);
  void assign(const std::vector<FrameHeader>& frames);  // replaces every frame
  std::size_t frames() const { return blocks_.size(); }

  std::string text() const;
  // Writes text() atomically (FILE.xdmf.tmp, rename; no fsync: a reader never sees a partial
  // file, and the sidecar can be rebuilt with `vibrodem export FILE.h5 --format xdmf`).
  // Throws io::WriteError naming the file and the cause.
  void write() const;
  const std::string& path() const { return xdmf_path_; }

 private:
  std::string h5_name_;  // XML-escaped file name of the trajectory
  std::string xdmf_path_;
  std::size_t n_;
  // Each block holds the marker '\x01' where the frame count goes.
  std::vector<std::string> blocks_;
  std::vector<std::string> box_blocks_;
};

}  // namespace vibrodem
