#include "data/blender_export.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "data/export_geometry.h"

namespace ivory {
namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;

json RgbJson(const Rgb& c) { return json::array({c[0], c[1], c[2]}); }

json MeshJson(const std::vector<Eigen::Vector3d>& positions,
              const std::vector<Eigen::Vector3i>& triangles) {
  json v = json::array(), f = json::array();
  for (const Eigen::Vector3d& p : positions) {
    v.push_back(p.x());
    v.push_back(p.y());
    v.push_back(p.z());
  }
  for (const Eigen::Vector3i& t : triangles) {
    f.push_back(t[0]);
    f.push_back(t[1]);
    f.push_back(t[2]);
  }
  return json{{"vertices", v}, {"triangles", f}};
}

// One Volume Scatter closure and a Volume Absorption closure: per-channel coefficients (1/mm)
// and the scatter closure's scalar anisotropy.
struct VolumeClosures {
  Rgb scatter = Rgb::Zero(), absorption = Rgb::Zero();
  double g = 0;
};

json VolumeJson(const VolumeClosures& v) {
  return json{{"scatter", RgbJson(v.scatter)}, {"g", v.g}, {"absorption", RgbJson(v.absorption)}};
}

std::string Format(const char* fmt, double a, double b = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

// The phase as one HG lobe. Cycles 3.4 does not render two Volume Scatter closures of one
// shader as their mixture (two identical lobes at β = 1/2 render 1.96x brighter than one:
// README "Export to Blender"), so a two-lobe phase becomes the lobe of the same mean cosine,
// β g1 + (1 − β) g2 (the quantity similarity theory keeps); a closure's anisotropy is one
// number, so channels that differ get their mean.
double OneLobeG(const TwoLobePhase& p, const std::string& what,
                std::vector<std::string>* warnings) {
  const Rgb mean_cosine = p.beta * p.g1 + (1 - p.beta) * p.g2;
  const bool two_lobes = ((p.beta > 1e-12 && p.beta < 1 - 1e-12) &&
                          ((p.g1 - p.g2).abs() > 1e-12)).any();
  if (two_lobes) {
    warnings->push_back(what + ": two HG lobes become one of their mean cosine g = " +
                        Format("%.4g", mean_cosine.mean()) +
                        " (Cycles does not render two scatter closures as their mixture)");
  }
  if (mean_cosine.maxCoeff() - mean_cosine.minCoeff() > 1e-12) {
    warnings->push_back(what + ": the phase differs between channels (mean cosine " +
                        Format("%.4g to %.4g", mean_cosine.minCoeff(), mean_cosine.maxCoeff()) +
                        "): Cycles gets their mean");
  }
  return mean_cosine.mean();
}

VolumeClosures MediumClosures(const Medium& m, const std::string& what,
                              std::vector<std::string>* warnings) {
  VolumeClosures v;
  v.scatter = m.albedo * m.sigma_t;
  v.absorption = (1 - m.albedo) * m.sigma_t;
  v.g = OneLobeG(m.phase, what + ".phase", warnings);
  return v;
}

// The dentin object's closures: Cycles adds them to the enamel's inside the dentin (closures
// of different objects' volumes do mix as they should: the two-region ball renders to 0.04 %).
VolumeClosures DentinExcess(const VolumeClosures& dentin, const VolumeClosures& enamel,
                            const std::string& what, std::vector<std::string>* warnings) {
  VolumeClosures v = dentin;
  auto excess = [&](const Rgb& d, const Rgb& e, const char* name) -> Rgb {
    const Rgb x = d - e;
    if ((x < -1e-12).any()) {
      warnings->push_back(what + ": the dentin's " + name +
                          " is below the enamel's in a channel; Cycles adds overlapping "
                          "volumes, so that channel gets the enamel's (difference clamped to 0)");
    }
    return x.max(0);
  };
  v.scatter = excess(dentin.scatter, enamel.scatter, "scattering σs");
  v.absorption = excess(dentin.absorption, enamel.absorption, "absorption σa");
  if ((enamel.scatter > 0).any() && std::abs(dentin.g - enamel.g) > 1e-12) {
    warnings->push_back(what +
                        ": the dentin's phase differs from the enamel's; inside the dentin "
                        "Cycles mixes the enamel's lobe with the dentin's by their σs");
  }
  return v;
}

json SurfaceJson(const Surface& s, const std::string& what, std::vector<std::string>* warnings) {
  if (!s.texture_file.empty()) {
    warnings->push_back(what + ": the absorption texture " + s.texture_file +
                        " is exported as its mean");
  }
  return json{{"eta", s.eta}, {"absorption", RgbJson(MeanAbsorption(s))}};
}

// The Python program; SCENE (the JSON above it) is all it reads.
constexpr char kScriptBody[] = R"PY(
import json
import math
import os
import sys
import time

import bpy


def parse_args():
    args = {}
    argv = sys.argv[sys.argv.index('--') + 1:] if '--' in sys.argv else []
    for a in argv:
        if not a.startswith('--') or '=' not in a:
            sys.exit("ivory export script: argument '%s' is not --key=value" % a)
        k, v = a[2:].split('=', 1)
        if k not in ('spp', 'seed', 'threads', 'images', 'out', 'save_blend'):
            sys.exit("ivory export script: unknown argument --%s" % k)
        args[k] = v
    return args


def link(obj):
    bpy.context.scene.collection.objects.link(obj)
    return obj


def make_mesh(name, mesh, flip=False, face_values=None):
    v = mesh['vertices']
    f = mesh['triangles']
    verts = [(v[i], v[i + 1], v[i + 2]) for i in range(0, len(v), 3)]
    tris = [(f[i], f[i + 2], f[i + 1]) if flip else (f[i], f[i + 1], f[i + 2])
            for i in range(0, len(f), 3)]
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], tris)
    me.update()
    for p in me.polygons:
        p.use_smooth = False  # ivory shades with geometric normals
    return me


def nodes_of(mat):
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new('ShaderNodeOutputMaterial')
    out.target = 'CYCLES'
    return nt, out


def rgb_node(nt, c):
    n = nt.nodes.new('ShaderNodeRGB')
    n.outputs[0].default_value = (c[0], c[1], c[2], 1.0)
    return n.outputs[0]


def add_shaders(nt, shaders):
    if not shaders:
        return None
    acc = shaders[0]
    for s in shaders[1:]:
        add = nt.nodes.new('ShaderNodeAddShader')
        nt.links.new(acc, add.inputs[0])
        nt.links.new(s, add.inputs[1])
        acc = add.outputs[0]
    return acc


def volume_output(nt, vol):
    # A scatter closure's coefficient is colour x density: density 1 and the coefficient as the
    # colour (Cycles does not clamp shader colours).
    shaders = []
    if max(vol['scatter']) > 0:
        s = nt.nodes.new('ShaderNodeVolumeScatter')
        nt.links.new(rgb_node(nt, vol['scatter']), s.inputs['Color'])
        s.inputs['Density'].default_value = 1.0
        s.inputs['Anisotropy'].default_value = vol['g']
        shaders.append(s.outputs[0])
    if max(vol['absorption']) > 0:
        # Volume Absorption's coefficient is (1 - colour) x density: density d = max σa.
        d = max(vol['absorption'])
        a = nt.nodes.new('ShaderNodeVolumeAbsorption')
        a.inputs['Color'].default_value = tuple(1.0 - x / d for x in vol['absorption']) + (1.0,)
        a.inputs['Density'].default_value = d
        shaders.append(a.outputs[0])
    return add_shaders(nt, shaders)


def thin_dielectric(nt, surface):
    # Reflect with F(|cos|, eta) (mirror, achromatic), else straight on with the absorption.
    # Cycles' Fresnel node uses 1/IOR on back faces; IOR = 1/eta there gives eta from both sides.
    eta = surface['eta']
    geo = nt.nodes.new('ShaderNodeNewGeometry')
    ior = nt.nodes.new('ShaderNodeMath')
    ior.operation = 'MULTIPLY_ADD'
    nt.links.new(geo.outputs['Backfacing'], ior.inputs[0])
    ior.inputs[1].default_value = 1.0 / eta - eta
    ior.inputs[2].default_value = eta
    fresnel = nt.nodes.new('ShaderNodeFresnel')
    nt.links.new(ior.outputs[0], fresnel.inputs['IOR'])
    transparent = nt.nodes.new('ShaderNodeBsdfTransparent')
    nt.links.new(rgb_node(nt, surface['absorption']), transparent.inputs['Color'])
    mirror = nt.nodes.new('ShaderNodeBsdfGlossy')
    mirror.distribution = 'SHARP'
    mirror.inputs['Color'].default_value = (1, 1, 1, 1)
    mix = nt.nodes.new('ShaderNodeMixShader')
    nt.links.new(fresnel.outputs[0], mix.inputs[0])
    nt.links.new(transparent.outputs[0], mix.inputs[1])
    nt.links.new(mirror.outputs[0], mix.inputs[2])
    return mix.outputs[0]


def medium_material(name, surface, vol):
    mat = bpy.data.materials.new(name)
    nt, out = nodes_of(mat)
    if surface is None:  # index-matched: the medium changes, nothing else
        t = nt.nodes.new('ShaderNodeBsdfTransparent')
        t.inputs['Color'].default_value = (1, 1, 1, 1)
        nt.links.new(t.outputs[0], out.inputs['Surface'])
    else:
        nt.links.new(thin_dielectric(nt, surface), out.inputs['Surface'])
    v = volume_output(nt, vol)
    if v is not None:
        nt.links.new(v, out.inputs['Volume'])
    mat.cycles.homogeneous_volume = True
    return mat


def diffuse_material(name, albedo):
    mat = bpy.data.materials.new(name)
    nt, out = nodes_of(mat)
    d = nt.nodes.new('ShaderNodeBsdfDiffuse')
    nt.links.new(rgb_node(nt, albedo), d.inputs['Color'])
    nt.links.new(d.outputs[0], out.inputs['Surface'])
    return mat


def add_object(name, mesh, mat, flip=False):
    me = make_mesh(name, mesh, flip)
    me.materials.append(mat)
    return link(bpy.data.objects.new(name, me))


def add_camera(cam):
    # OpenCV pinhole -> Blender: sensor fit horizontal, lens from fx, shifts from the principal
    # point (both in units of the width), pixel aspect from fy/fx; axes (x, -y, -z).
    w, h = cam['width'], cam['height']
    data = bpy.data.cameras.new(cam['name'])
    data.sensor_fit = 'HORIZONTAL'
    data.sensor_width = 36.0
    data.lens = cam['fx'] * data.sensor_width / w
    data.shift_x = (0.5 * w - cam['cx']) / w
    data.shift_y = (cam['cy'] - 0.5 * h) * (cam['fx'] / cam['fy']) / w
    data.clip_start = 1e-3
    data.clip_end = 1e7
    obj = link(bpy.data.objects.new(cam['name'], data))
    r = cam['rotation']  # world_to_camera R, row-major
    t = cam['translation']
    R = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]]
    c = [-sum(R[j][i] * t[j] for j in range(3)) for i in range(3)]  # centre: -R^T t
    flip = (1.0, -1.0, -1.0)
    from mathutils import Matrix
    m = Matrix.Identity(4)
    for i in range(3):
        for j in range(3):
            m[i][j] = R[j][i] * flip[j]  # (R^T diag(1, -1, -1))[i][j]
        m[i][3] = c[i]
    obj.matrix_world = m
    return obj


def add_light(light):
    i = light['intensity']
    peak = max(i)
    data = bpy.data.lights.new(light['name'], 'POINT')
    data.energy = 4.0 * math.pi * peak  # Cycles: watts = 4 pi x radiant intensity
    data.color = tuple(x / peak for x in i) if peak > 0 else (1, 1, 1)
    data.shadow_soft_size = 0.0
    data.cycles.max_bounces = 1024
    obj = link(bpy.data.objects.new(light['name'], data))
    obj.location = light['position']
    return obj


def main():
    args = parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = 'CYCLES'
    cy = scene.cycles
    cy.device = 'CPU'
    cy.samples = int(args.get('spp', SCENE['render']['spp']))
    cy.seed = int(args.get('seed', SCENE['render']['seed'])) % (1 << 31)
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.blur_glossy = 0.0
    cy.caustics_reflective = True
    cy.caustics_refractive = True
    depth = SCENE['render']['max_depth']
    cy.max_bounces = 4096
    cy.volume_bounces = depth
    cy.diffuse_bounces = depth
    cy.glossy_bounces = 4096
    cy.transmission_bounces = 4096
    cy.transparent_max_bounces = 4096
    cy.pixel_filter_type = 'BOX'
    cy.filter_width = 1.0
    threads = int(args.get('threads', SCENE['threads']))
    scene.render.threads_mode = 'FIXED' if threads > 0 else 'AUTO'
    if threads > 0:
        scene.render.threads = threads
    world = bpy.data.worlds.new('black')
    world.use_nodes = True
    world.node_tree.nodes['Background'].inputs['Strength'].default_value = 0.0
    scene.world = world
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None'
    scene.render.image_settings.file_format = 'OPEN_EXR'
    scene.render.image_settings.color_mode = 'RGB'
    scene.render.image_settings.color_depth = '32'
    scene.render.film_transparent = False

    for t in SCENE['teeth']:
        enamel = medium_material(t['name'] + '_enamel', t['surface'], t['enamel'])
        add_object(t['name'] + '_enamel', t['enamel_mesh'], enamel)
        dentin = medium_material(t['name'] + '_dentin', None, t['dentin_excess'])
        add_object(t['name'] + '_dentin', t['dentin_mesh'], dentin)
    for g in SCENE['gums']:
        add_object(g['name'], g['mesh'], medium_material(g['name'], g['surface'], g['medium']))
    for d in SCENE['diffuse']:
        add_object(d['name'], d['mesh'], diffuse_material(d['name'], d['albedo']))
    cameras = {c['name']: (c, add_camera(c)) for c in SCENE['cameras']}
    lights = {l['name']: add_light(l) for l in SCENE['lights']}

    pairs = [tuple(p) for p in SCENE['images']]
    if 'images' in args and args['images'] != 'all':
        pairs = []
        for item in args['images'].split(','):
            if ':' not in item:
                sys.exit("ivory export script: --images: '%s' is not CAMERA:LIGHT" % item)
            c, l = item.split(':', 1)
            if c not in cameras or l not in lights:
                sys.exit("ivory export script: --images: no camera:light '%s'" % item)
            pairs.append((c, l))
    out_dir = args.get('out', os.getcwd())
    os.makedirs(out_dir, exist_ok=True)
    if 'save_blend' in args:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args['save_blend']))
    for c, l in pairs:
        cam, obj = cameras[c]
        scene.camera = obj
        scene.render.resolution_x = cam['width']
        scene.render.resolution_y = cam['height']
        scene.render.resolution_percentage = 100
        scene.render.pixel_aspect_x = max(1.0, cam['fx'] / cam['fy'])
        scene.render.pixel_aspect_y = max(1.0, cam['fy'] / cam['fx'])
        for name, lo in lights.items():
            lo.hide_render = name != l
        path = os.path.join(out_dir, '%s_%s.exr' % (c, l))
        scene.render.filepath = path
        start = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        print('ivory export script: rendered %s in %.3f s (%d spp, %s threads)' %
              (path, time.perf_counter() - start, cy.samples, threads or 'all'), flush=True)


main()
)PY";

}  // namespace

BlenderExport ExportBlenderScript(const Scene& scene, const BlenderExportOptions& options) {
  BlenderExport out;
  std::vector<std::string>& warnings = out.warnings;
  json s;
  s["render"] = {{"spp", scene.render.spp},
                 {"seed", scene.render.seed},
                 {"max_depth", scene.render.max_depth}};
  s["threads"] = options.threads;
  s["cameras"] = json::array();
  for (const Camera& c : scene.cameras) {
    json r = json::array(), t = json::array();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r.push_back(c.world_to_camera(i, j));
      t.push_back(c.world_to_camera(i, 3));
    }
    s["cameras"].push_back({{"name", c.name},
                            {"width", c.width},
                            {"height", c.height},
                            {"fx", c.fx},
                            {"fy", c.fy},
                            {"cx", c.cx},
                            {"cy", c.cy},
                            {"rotation", r},
                            {"translation", t}});
  }
  s["lights"] = json::array();
  for (const PointLight& l : scene.lights) {
    s["lights"].push_back({{"name", l.name},
                           {"position", {l.position.x(), l.position.y(), l.position.z()}},
                           {"intensity", RgbJson(l.intensity)}});
  }
  s["teeth"] = json::array();
  bool blend_matters = false;
  for (size_t i = 0; i < scene.teeth.size(); ++i) {
    const Tooth& t = scene.teeth[i];
    const std::string what = "teeth[" + std::to_string(i) + "]";
    std::vector<Eigen::Vector3d> dentin;
    std::string error;
    if (!DentinAtWeights(t, &dentin, &error)) {
      warnings.push_back(what + ": dentin modes not applied: " + error);
    }
    const VolumeClosures enamel = MediumClosures(t.enamel, what + ".enamel", &warnings);
    const VolumeClosures dentin_medium = MediumClosures(t.dentin, what + ".dentin", &warnings);
    if (((t.enamel.albedo - t.dentin.albedo).abs() > 1e-12).any() ||
        std::abs(enamel.g - dentin_medium.g) > 1e-12) {
      blend_matters = true;
    }
    s["teeth"].push_back(
        {{"name", t.name},
         {"enamel_mesh", MeshJson(t.enamel_mesh.positions, t.enamel_mesh.triangles)},
         {"dentin_mesh", MeshJson(dentin, t.dentin_mesh.triangles)},
         {"surface", SurfaceJson(t.surface, what + ".surface", &warnings)},
         {"enamel", VolumeJson(enamel)},
         {"dentin_excess",
          VolumeJson(DentinExcess(dentin_medium, enamel, what, &warnings))}});
  }
  if (blend_matters) {
    warnings.push_back(
        "enamel and dentin differ in albedo or phase: the sigmoid blend near the dentin surface "
        "(render.blend_scale " +
        Format("%.3g", scene.render.blend_scale) + " mm) is not carried into Cycles");
  }
  s["gums"] = json::array();
  for (size_t i = 0; i < scene.gums.size(); ++i) {
    const Gums& g = scene.gums[i];
    const std::string what = "gums[" + std::to_string(i) + "]";
    s["gums"].push_back({{"name", g.name},
                         {"mesh", MeshJson(g.mesh.positions, g.mesh.triangles)},
                         {"surface", SurfaceJson(g.surface, what + ".surface", &warnings)},
                         {"medium", VolumeJson(MediumClosures(g.medium, what, &warnings))}});
  }
  if (!scene.gums.empty() && !scene.teeth.empty()) {
    warnings.push_back(
        "gums and teeth: where their meshes overlap Cycles adds both media (ivory: the tooth's)");
  }
  s["diffuse"] = json::array();
  for (const DiffuseObject& d : scene.diffuse) {
    s["diffuse"].push_back({{"name", d.name},
                            {"mesh", MeshJson(d.mesh.positions, d.mesh.triangles)},
                            {"albedo", RgbJson(d.albedo)}});
  }
  s["images"] = json::array();
  for (const Photo& p : scene.images) s["images"].push_back({p.camera, p.light});
  if (scene.images.empty()) {
    for (const Camera& c : scene.cameras) {
      for (const PointLight& l : scene.lights) s["images"].push_back({c.name, l.name});
    }
  }

  std::string& py = out.script;
  py = "# Written by ivory_export --format=blender: the ivory scene for Blender Cycles.\n"
       "#   blender -b --factory-startup --python THIS_FILE -- [--spp=N] [--seed=S] "
       "[--threads=T]\n"
       "#       [--images=CAMERA:LIGHT,...] [--out=DIR] [--save_blend=FILE.blend]\n"
       "# renders CAMERA_LIGHT.exr (linear) into DIR (default: the working folder).\n";
  for (const std::string& w : warnings) py += "# Approximation: " + w + "\n";
  // JSON is read by json.loads from a raw triple-quoted string: a ' can occur only inside a
  // JSON string (a name), where \u0027 means the same.
  std::string text = s.dump();
  for (size_t at = text.find('\''); at != std::string::npos; at = text.find('\'', at)) {
    text.replace(at, 1, "\\u0027");
  }
  py += "SCENE = __import__('json').loads(r'''" + text + "''')\n";
  py += kScriptBody;
  return out;
}

}  // namespace ivory
