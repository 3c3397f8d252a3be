#include "ui/twin_renderer.h"

#include <algorithm>
#include <stdexcept>

#include "core/mesh_decimation.h"
#include "ui/gl.h"
#include "ui/gl_camera.h"
#include "ui/gl_program.h"

namespace twinlabel::ui {
namespace {

const char* kMeshVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 clip_from_twin;
uniform mat3 cam_from_twin_rot;
out vec3 normal_cam;
void main() {
  gl_Position = clip_from_twin * vec4(position, 1.0);
  normal_cam = cam_from_twin_rot * normal;
})";

const char* kMeshFragment = R"(#version 330 core
in vec3 normal_cam;
uniform vec4 color;
uniform int flat_shading;
out vec4 frag;
void main() {
  if (flat_shading != 0) { frag = color; return; }
  float lambert = length(normal_cam) > 0.0 ? abs(normalize(normal_cam).z) : 1.0;
  frag = vec4(color.rgb * (0.35 + 0.65 * lambert), color.a);
})";

const char* kQuadVertex = R"(#version 330 core
const vec2 corners[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
void main() { gl_Position = vec4(corners[gl_VertexID], 0.0, 1.0); })";

// A pixel is on the contour when it is covered and some pixel within `radius` is uncovered or of another colour.
const char* kContourFragment = R"(#version 330 core
uniform sampler2D scene;
uniform int radius;
out vec4 frag;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  ivec2 size = textureSize(scene, 0);
  vec4 c = texelFetch(scene, p, 0);
  if (c.a == 0.0) { frag = vec4(0.0); return; }
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx) {
      if (dx * dx + dy * dy > radius * radius) continue;
      ivec2 q = p + ivec2(dx, dy);
      if (q.x < 0 || q.y < 0 || q.x >= size.x || q.y >= size.y) continue;
      vec4 n = texelFetch(scene, q, 0);
      if (n.a == 0.0 || distance(n.rgb, c.rgb) > 0.01) { frag = vec4(c.rgb, 1.0); return; }
    }
  frag = vec4(0.0);
})";

struct GpuBuffers {
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLsizei num_indices = 0;
};

struct GpuMesh {
  GpuBuffers full;
  GpuBuffers coarse;  // num_indices 0: no coarse level (the full mesh is drawn)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

// Structures with more faces than this get a coarse level of detail of a tenth of them (at least kMinCoarseFaces).
// A twentieth drew no faster on llvmpipe (bench_ui): below this the cost is the fill, not the triangles.
constexpr size_t kCoarseAboveFaces = 100000;
constexpr size_t kMinCoarseFaces = 20000;

// Positions and normals interleaved in one buffer, faces in another; mesh normals must be per vertex.
GpuBuffers Upload(const TriangleMesh& mesh) {
  std::vector<float> interleaved;
  interleaved.reserve(mesh.positions.size() * 6);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) interleaved.push_back(mesh.positions[i][k]);
    for (int k = 0; k < 3; ++k) interleaved.push_back(mesh.normals[i][k]);
  }
  GpuBuffers g;
  g.num_indices = static_cast<GLsizei>(mesh.faces.size() * 3);
  glGenVertexArrays(1, &g.vao);
  glBindVertexArray(g.vao);
  glGenBuffers(1, &g.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)), interleaved.data(),
               GL_STATIC_DRAW);
  glGenBuffers(1, &g.ebo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.faces.size() * sizeof(mesh.faces[0])),
               mesh.faces.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  return g;
}

void Free(GpuBuffers& g) {
  if (g.vao == 0) return;
  glDeleteVertexArrays(1, &g.vao);
  glDeleteBuffers(1, &g.vbo);
  glDeleteBuffers(1, &g.ebo);
  g = GpuBuffers();
}

}  // namespace

struct TwinRenderer::Impl {
  GLuint mesh_program = 0, contour_program = 0, quad_vao = 0;
  std::vector<GpuMesh> meshes;
  std::vector<StructureStyle> twin_styles;
  BoundingBox bounds;
  struct Target {
    Framebuffer scene, contour;
    bool silhouette = false;
    const Framebuffer& Output() const { return silhouette ? contour : scene; }
  };
  std::vector<std::unique_ptr<Target>> targets;
  Target& Slot(int slot) {
    if (slot < 0 || slot > 64) throw std::out_of_range("TwinRenderer: slot out of range");
    while (static_cast<int>(targets.size()) <= slot) targets.push_back(std::make_unique<Target>());
    return *targets[slot];
  }
  const Framebuffer& Output(int slot) const {
    static const Framebuffer kEmpty;
    if (slot < 0 || slot >= static_cast<int>(targets.size())) return kEmpty;
    return targets[slot]->Output();
  }

  void FreeMeshes() {
    for (GpuMesh& m : meshes) {
      Free(m.full);
      Free(m.coarse);
    }
    meshes.clear();
  }
};

const char* RenderModeName(RenderMode mode) {
  switch (mode) {
    case RenderMode::kSolid: return "solid";
    case RenderMode::kTransparent: return "transparent";
    case RenderMode::kWireframe: return "wireframe";
    case RenderMode::kSilhouette: return "silhouette";
    case RenderMode::kSeeThrough: return "see-through";
  }
  return "?";
}

TwinRenderer::TwinRenderer() : impl_(std::make_unique<Impl>()) {
  impl_->mesh_program = CompileProgram(kMeshVertex, kMeshFragment);
  impl_->contour_program = CompileProgram(kQuadVertex, kContourFragment);
  glGenVertexArrays(1, &impl_->quad_vao);
}

TwinRenderer::~TwinRenderer() {
  impl_->FreeMeshes();
  impl_->targets.clear();
  glDeleteProgram(impl_->mesh_program);
  glDeleteProgram(impl_->contour_program);
  glDeleteVertexArrays(1, &impl_->quad_vao);
}

void TwinRenderer::SetTwin(const PatientTwin& twin) {
  impl_->FreeMeshes();
  impl_->twin_styles.clear();
  impl_->bounds = twin.Bounds();
  num_triangles_ = 0;
  num_coarse_triangles_ = 0;
  for (const TwinStructure& s : twin.structures) {
    impl_->twin_styles.push_back({s.color, s.opacity, s.visible});
    TriangleMesh mesh = s.mesh;
    if (mesh.normals.size() != mesh.positions.size()) mesh.ComputeVertexNormals();
    GpuMesh g;
    g.centroid = mesh.Bounds().Center();
    g.full = Upload(mesh);
    num_triangles_ += mesh.faces.size();
    if (mesh.faces.size() > kCoarseAboveFaces) {
      MeshDecimationOptions lod;
      lod.target_faces = std::max(kMinCoarseFaces, mesh.faces.size() / 10);
      const MeshDecimationResult coarse = DecimateByClustering(mesh, lod);
      g.coarse = Upload(coarse.mesh);
      num_coarse_triangles_ += coarse.mesh.faces.size();
    } else {
      num_coarse_triangles_ += mesh.faces.size();
    }
    impl_->meshes.push_back(g);
  }
}

void TwinRenderer::Render(const CameraModel& camera, const Rigid3& cam_from_twin,
                          const TwinRenderOptions& options, int slot) {
  if (!options.Check()) throw std::invalid_argument("TwinRenderOptions: near_mm and contour_px must be positive");
  Impl& d = *impl_;
  Impl::Target& target = d.Slot(slot);
  target.scene.Resize(camera.width, camera.height, true);
  target.scene.Bind();
  glClearColor(0, 0, 0, 0);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  target.silhouette = options.mode == RenderMode::kSilhouette;

  // Far plane: beyond the farthest bounding-box corner (the depth range only has to contain the twin).
  double far_mm = options.far_mm;
  if (far_mm <= 0) {
    far_mm = options.near_mm * 10.0;
    if (!d.bounds.Empty()) {
      const Eigen::Vector3d c = cam_from_twin * d.bounds.Center();
      far_mm = std::max(far_mm, c.z() + d.bounds.Diagonal() + 10.0);
    }
  }
  const std::vector<StructureStyle>& styles = options.styles.empty() ? d.twin_styles : options.styles;
  const Eigen::Matrix4f clip = GlClipFromTwin(camera, cam_from_twin, options.near_mm, far_mm);
  const Eigen::Matrix3f rot = cam_from_twin.RotationMatrix().cast<float>();
  glUseProgram(d.mesh_program);
  glUniformMatrix4fv(glGetUniformLocation(d.mesh_program, "clip_from_twin"), 1, GL_FALSE, clip.data());
  glUniformMatrix3fv(glGetUniformLocation(d.mesh_program, "cam_from_twin_rot"), 1, GL_FALSE, rot.data());
  const bool flat = options.flat || options.mode == RenderMode::kSilhouette;
  glUniform1i(glGetUniformLocation(d.mesh_program, "flat_shading"), flat ? 1 : 0);
  const GLint color_loc = glGetUniformLocation(d.mesh_program, "color");
  glDisable(GL_CULL_FACE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_SCISSOR_TEST);
  glPolygonMode(GL_FRONT_AND_BACK, options.mode == RenderMode::kWireframe ? GL_LINE : GL_FILL);

  auto draw = [&](size_t i, float alpha) {
    const StructureStyle& st = i < styles.size() ? styles[i] : StructureStyle{};
    glUniform4f(color_loc, st.color.x(), st.color.y(), st.color.z(), alpha);
    const GpuMesh& m = d.meshes[i];
    const GpuBuffers& buffers = options.coarse && m.coarse.num_indices > 0 ? m.coarse : m.full;
    glBindVertexArray(buffers.vao);
    glDrawElements(GL_TRIANGLES, buffers.num_indices, GL_UNSIGNED_INT, nullptr);
  };
  auto visible = [&](size_t i) { return i >= styles.size() || styles[i].visible; };

  if (options.mode == RenderMode::kSeeThrough) {
    // Each structure alone: its depth buffer cleared before it, blended over what is drawn already.
    std::vector<size_t> order;
    if (options.order.empty())
      for (size_t i = 0; i < d.meshes.size(); ++i) order.push_back(i);
    for (int i : options.order)
      if (i >= 0 && static_cast<size_t>(i) < d.meshes.size()) order.push_back(static_cast<size_t>(i));
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    for (size_t i : order) {
      const float opacity = i < styles.size() ? styles[i].opacity : 1.0f;
      if (!visible(i) || opacity <= 0.0f) continue;
      glClear(GL_DEPTH_BUFFER_BIT);
      draw(i, std::min(opacity, 1.0f));
    }
    glDisable(GL_BLEND);
  }
  // Opaque pass (all structures except in transparent mode, where only those with opacity ~1).
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  std::vector<size_t> blended;
  for (size_t i = 0; i < d.meshes.size() && options.mode != RenderMode::kSeeThrough; ++i) {
    if (!visible(i)) continue;
    const float opacity = i < styles.size() ? styles[i].opacity : 1.0f;
    if (options.mode == RenderMode::kTransparent && opacity < 0.999f) {
      blended.push_back(i);
      continue;
    }
    draw(i, 1.0f);
  }
  if (!blended.empty()) {
    // Back to front by the depth of each structure's box centre; depth test on, depth writes off.
    std::sort(blended.begin(), blended.end(), [&](size_t a, size_t b) {
      return (cam_from_twin * d.meshes[a].centroid).z() > (cam_from_twin * d.meshes[b].centroid).z();
    });
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    for (size_t i : blended) draw(i, std::max(0.02f, styles[i].opacity));
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }
  glBindVertexArray(0);
  glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
  glDisable(GL_DEPTH_TEST);

  if (target.silhouette) {
    target.contour.Resize(camera.width, camera.height, false);
    target.contour.Bind();
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(d.contour_program);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, target.scene.texture());
    glUniform1i(glGetUniformLocation(d.contour_program, "scene"), 0);
    glUniform1i(glGetUniformLocation(d.contour_program, "radius"), options.contour_px);
    glBindVertexArray(d.quad_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
  }
  glUseProgram(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

unsigned int TwinRenderer::texture(int slot) const { return impl_->Output(slot).texture(); }
int TwinRenderer::width(int slot) const { return impl_->Output(slot).width(); }
int TwinRenderer::height(int slot) const { return impl_->Output(slot).height(); }

std::vector<uint8_t> TwinRenderer::ReadRgba(int slot) const {
  const Framebuffer& fb = impl_->Output(slot);
  std::vector<uint8_t> rgba(static_cast<size_t>(fb.width()) * fb.height() * 4);
  if (rgba.empty()) return rgba;
  fb.Bind();
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, fb.width(), fb.height(), GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return rgba;
}

std::vector<uint8_t> TwinRenderer::ReadMask(int slot) const {
  const std::vector<uint8_t> rgba = ReadRgba(slot);
  std::vector<uint8_t> mask(rgba.size() / 4);
  for (size_t i = 0; i < mask.size(); ++i) mask[i] = rgba[4 * i + 3] > 0 ? 255 : 0;
  return mask;
}

double MaskIoU(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("MaskIoU: masks differ in size");
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const bool x = a[i] != 0, y = b[i] != 0;
    inter += x && y;
    uni += x || y;
  }
  return uni == 0 ? 1.0 : static_cast<double>(inter) / static_cast<double>(uni);
}

}  // namespace twinlabel::ui
