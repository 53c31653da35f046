// ivory_prepare: a tooth of an ivory scene from segmented micro-CT / CBCT solids, or from an
// outer scan of the crown and the tooth's type (issue 17).
// Writes DIR/meshes/NAME_enamel.obj (the outer surface), NAME_dentin.obj (the core), the three
// dentin modes, DIR/tooth.json (one teeth[] entry of ivory.scene/1, ready to paste), and
// DIR/prepare_report.json (what was changed, measured); --into merges the tooth into a scene.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "data/file_util.h"
#include "data/json_reader.h"
#include "data/scene.h"
#include "model/literature.h"
#include "prepare/camera_prepare.h"
#include "prepare/dentin_modes.h"
#include "prepare/photo_preparation_main.h"
#include "prepare/scene_assembly.h"
#include "prepare/tooth_from_scan.h"
#include "prepare/tooth_from_solids.h"

DEFINE_string(enamel_solid, "", "The enamel solid (.stl, .ply or .obj), closed, mm.");
DEFINE_string(dentin_solid, "",
              "The dentin solid, sharing the dentin-enamel junction's vertices with the enamel "
              "solid; an inner shell (the pulp cavity) is filled.");
DEFINE_string(pulp_solid, "", "Optional: the pulp solid (checked to lie in the dentin; filled).");
DEFINE_string(outer_scan, "",
              "Instead of the solids: an outer scan of the crown (.stl, .ply or .obj, mm), one "
              "tooth, usually open at the gum line; needs --tooth_type (the template aligned "
              "to it gives the dentin).");
DEFINE_bool(close_holes, false,
            "--outer_scan: close each opening of the scan (a fan from the opening's centroid).");
DEFINE_string(out, "", "Output folder (created).");
DEFINE_string(name, "11", "The tooth's name in the scene (FDI number, e.g. 11).");
DEFINE_string(tooth_type, "incisor",
              "incisor, canine, premolar or molar (the media; with --outer_scan also the "
              "template, and then required).");
DEFINE_double(clearance, 0.05, "Least distance of the dentin to the outer surface, mm.");
DEFINE_double(scale, 1.0, "Scale applied to the solids (1000: they are in metres).");
DEFINE_double(weld_tolerance, 1e-5, "Junction vertices closer than this are one vertex, mm.");
DEFINE_bool(modes, true, "Write the three dentin modes (buccal, proximal, occlusal).");
DEFINE_double(mode_distance, 0.3, "How far a mode weight of 1 moves the dentin's crown, mm.");
DEFINE_string(into, "",
              "Optional scene.json: writes DIR/scene.json, that scene with this tooth added (or "
              "replacing the tooth of the same name), its relative paths rebased to DIR.");

// Cameras (issue 18; prepare/camera_prepare.h).
DEFINE_string(opencv_calibration, "",
              "Cameras from OpenCV FileStorage files (YAML .yml/.yaml, XML .xml, JSON .json; "
              "comma-separated, one camera each): camera_matrix|K, distortion_coefficients|D, "
              "rvec|R, tvec|T, image_width+image_height|image_size. Writes DIR/cameras.json and "
              "DIR/distortion.json.");
DEFINE_string(camera_name, "",
              "--opencv_calibration: the cameras' names, comma-separated (default: each file's "
              "name without extension).");
DEFINE_string(colmap_model, "",
              "Cameras from a COLMAP text model: DIR/cameras.txt (SIMPLE_PINHOLE, PINHOLE, "
              "SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV) and DIR/images.txt; one camera per "
              "image, named after the image file without its extension.");
DEFINE_int32(opencv_view, -1,
             "--opencv_calibration: take the extrinsics from row N (0-based) of "
             "extrinsic_parameters, the per-view board poses of OpenCV's calibration samples "
             "(the board of view N is the world); -1: rvec|R and tvec|T.");
DEFINE_double(scale_to_mm, 1.0,
              "Multiplies the calibration's translations: mm per unit (1000 for metres).");
DEFINE_string(undistort_photos, "",
              "Photos (what OpenImageIO reads; comma-separated, globs allowed) to resample to "
              "their camera's ideal pinhole: DIR/undistorted/NAME.exr and NAME_valid.png.");
DEFINE_string(undistort_masks, "",
              "--undistort_photos: their masks (one per photo, or one for all; valid where the "
              "first channel is nonzero); default: every pixel valid.");
DEFINE_string(photo_camera, "",
              "--undistort_photos: the camera that took them (default: the only camera, else the "
              "camera named after each photo file).");
DEFINE_string(calibration_dir, "",
              "--undistort_photos without an import: the folder an earlier run wrote "
              "cameras.json and distortion.json to (default: --out).");

// The assembling command (issue 18 part 5; prepare/scene_assembly.h). --photos, --masks and
// --cameras are photo_preparation_main.cc's flags, read here with their --assemble meaning.
DEFINE_bool(assemble, false,
            "Write --out/scene.json from --cameras, --lights, --teeth [--gums] [--diffuse] and "
            "--photos [--masks] or --photo_pairs, validated by the scene loader with every mesh "
            "and photo.");
DEFINE_string(lights, "", "--assemble: a lights.json (or any JSON with lights[]).");
DEFINE_string(teeth, "",
              "--assemble: tooth.json files, comma-separated (one tooth object, or JSON with "
              "teeth[], e.g. a scene.json); mesh paths relative to each file.");
DEFINE_string(gums, "", "--assemble: JSON files with gums[], comma-separated.");
DEFINE_string(diffuse, "", "--assemble: JSON files with diffuse[], comma-separated.");
DEFINE_string(photo_pairs, "",
              "--assemble: instead of matching --photos by name (CAMERA_LIGHT[_linear].EXT), "
              "camera:light:file[:mask],... ");
DEFINE_string(render_settings, "", "--assemble: a JSON whose \"render\" object is taken.");
DECLARE_string(cameras);
DECLARE_string(photos);
DECLARE_string(masks);

namespace ivory {
namespace {

CameraPrepareOptions CameraFlags() {
  CameraPrepareOptions o;
  o.opencv_calibration = FLAGS_opencv_calibration;
  o.camera_name = FLAGS_camera_name;
  o.colmap_model = FLAGS_colmap_model;
  o.scale_to_mm = FLAGS_scale_to_mm;
  o.opencv_view = FLAGS_opencv_view;
  o.undistort_photos = FLAGS_undistort_photos;
  o.undistort_masks = FLAGS_undistort_masks;
  o.photo_camera = FLAGS_photo_camera;
  o.calibration_dir = FLAGS_calibration_dir;
  o.out = FLAGS_out;
  return o;
}

int Fail(const std::string& message, int code = 2) {
  std::fprintf(stderr, "ivory_prepare: %s\n", message.c_str());
  return code;
}

std::string Rebase(const std::string& file, const std::string& from_dir,
                   const std::string& to_dir) {
  if (file.empty() || std::filesystem::path(file).is_absolute()) return file;
  const std::filesystem::path absolute =
      std::filesystem::absolute(ResolvePath(from_dir, file)).lexically_normal();
  return absolute.lexically_relative(std::filesystem::absolute(to_dir).lexically_normal()).string();
}

// The scene at `path` with its relative file names valid from `dir`.
bool LoadRebased(const std::string& path, const std::string& dir, Scene* scene,
                 std::string* error) {
  SceneLoadOptions o;
  o.load_meshes = false;
  o.load_photos = false;
  if (!LoadScene(path, o, scene, error)) return false;
  auto re = [&](std::string* f) { *f = Rebase(*f, scene->base_dir, dir); };
  for (Tooth& t : scene->teeth) {
    re(&t.enamel_mesh_file);
    re(&t.dentin_mesh_file);
    for (std::string& m : t.dentin_mode_files) re(&m);
    re(&t.surface.texture_file);
  }
  for (Gums& g : scene->gums) {
    re(&g.mesh_file);
    re(&g.surface.texture_file);
  }
  for (DiffuseObject& d : scene->diffuse) re(&d.mesh_file);
  for (Photo& p : scene->images) {
    re(&p.file);
    re(&p.mask_file);
  }
  scene->base_dir = dir;
  return true;
}

Json Vector(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json ScanJson(const ScanReport& s, ToothType type) {
  Json j = Json::object();
  j["scan_triangles"] = s.scan_triangles;
  j["scan_vertices"] = s.scan_vertices;
  j["open_edges"] = s.open_edges;
  j["openings_closed"] = s.holes_closed;
  j["template"] = ToothTypeName(type);
  const TemplateAlignment& a = s.alignment;
  Json al = Json::object();
  al["rms_mm"] = a.rms_mm;
  al["rms_scan_to_template_mm"] = a.rms_scan_to_template_mm;
  al["rms_template_to_scan_mm"] = a.rms_template_to_scan_mm;
  al["pairs_scan_to_template"] = a.scan_pairs;
  al["pairs_template_to_scan"] = a.template_pairs;
  // Along the template's canonical axes: x mesio-distal, y axial, z labio-lingual.
  al["scale_mesiodistal_axial_labiolingual"] = Vector(a.scale);
  al["rotation_rows"] =
      Json::array({Vector(a.rotation.row(0).transpose()), Vector(a.rotation.row(1).transpose()),
                   Vector(a.rotation.row(2).transpose())});
  al["translation_mm"] = Vector(a.translation);
  al["icp_iterations"] = a.iterations;
  al["initial_orientations_tried"] = a.candidates_tried;
  j["alignment"] = std::move(al);
  j["dentin_cut_normal"] = Vector(s.cut_normal);
  j["dentin_cut_offset_mm"] = s.cut_offset;
  j["template_dentin_triangles"] = s.template_dentin_triangles;
  j["cut_dentin_triangles"] = s.cut_dentin_triangles;
  j["dentin_vertices_pulled_in"] = s.dentin_vertices_outside;
  j["dentin_max_outside_mm"] = s.dentin_max_outside_mm;
  return j;
}

Json ReportJson(const PrepareReport& r, const PrepareOptions& o, const ModeReport* modes,
                const ScanReport* scan, ToothType type) {
  Json j = Json::object();
  j["clearance_mm"] = o.clearance_mm;
  j["scale"] = o.scale;
  j["enamel_triangles"] = r.enamel_triangles;
  j["dentin_triangles"] = r.dentin_triangles;
  if (scan != nullptr) {
    j["outer_scan"] = ScanJson(*scan, type);
  } else {
    j["junction_face_pairs_removed"] = r.junction_face_pairs;
    j["dentin_inner_shells_filled"] = r.dentin_inner_shells;
    j["dentin_genus"] = r.dentin_genus;
    j["pulp_volume_filled_mm3"] = r.pulp_volume_mm3;
  }
  j["dentin_solid_volume_mm3"] = r.dentin_solid_volume_mm3;
  j["dentin_filled_volume_mm3"] = r.dentin_filled_volume_mm3;
  j["dentin_core_volume_mm3"] = r.dentin_core_volume_mm3;
  j["dentin_volume_change_by_clearance_mm3"] =
      r.dentin_core_volume_mm3 - r.dentin_filled_volume_mm3;
  j["dentin_area_mm2"] = r.dentin_area_mm2;
  j["moved_area_mm2"] = r.moved_area_mm2;
  j["dentin_vertices"] = r.dentin_vertices;
  j["vertices_moved"] = r.vertices_moved;
  j["vertices_merged_at_folds"] = r.vertices_merged;
  j["max_displacement_mm"] = r.max_displacement_mm;
  j["mean_displacement_mm"] = r.mean_displacement_mm;
  j["min_enamel_thickness_before_mm"] = r.min_thickness_before_mm;
  j["min_enamel_thickness_after_mm"] = r.min_thickness_after_mm;
  j["max_enamel_thickness_increase_mm"] = r.max_thickness_increase_mm;
  j["passes"] = r.iterations;
  if (modes != nullptr) {
    Json m = Json::object();
    m["distance_mm"] = modes->distance_mm;
    m["max_displacement_mm"] =
        Json::array({modes->max_displacement_mm[0], modes->max_displacement_mm[1],
                     modes->max_displacement_mm[2]});
    m["admissible_weight_box"] = Json::array({-modes->weight_bound, modes->weight_bound});
    m["long_axis"] =
        Json::array({modes->frame.axial.x(), modes->frame.axial.y(), modes->frame.axial.z()});
    j["dentin_modes"] = std::move(m);
  }
  return j;
}

int Main() {
  const bool from_scan = !FLAGS_outer_scan.empty();
  const bool any_solid =
      !FLAGS_enamel_solid.empty() || !FLAGS_dentin_solid.empty() || !FLAGS_pulp_solid.empty();
  if (WantsCameraPreparation(CameraFlags())) {
    if (from_scan || any_solid) {
      return Fail(
          "the cameras (--opencv_calibration, --colmap_model, --undistort_photos) and "
          "the tooth (--outer_scan, --enamel_solid, ...) are separate runs");
    }
    return RunCameraPreparation(CameraFlags());
  }
  if (from_scan && any_solid) {
    return Fail("--outer_scan=" + FLAGS_outer_scan +
                " and --enamel_solid/--dentin_solid/--pulp_solid are mutually exclusive: give "
                "either an outer scan or the segmented solids");
  }
  if (!from_scan && !any_solid) {
    return Fail(
        "no input: give --outer_scan=FILE --tooth_type=TYPE [--close_holes], or "
        "--enamel_solid=FILE --dentin_solid=FILE [--pulp_solid=FILE]; or, for cameras, "
        "--opencv_calibration=FILE, --colmap_model=DIR or --undistort_photos=FILES");
  }
  if (!from_scan && FLAGS_enamel_solid.empty()) return Fail("--enamel_solid is required");
  if (!from_scan && FLAGS_dentin_solid.empty()) return Fail("--dentin_solid is required");
  if (from_scan && gflags::GetCommandLineFlagInfoOrDie("tooth_type").is_default) {
    return Fail(
        "--outer_scan needs --tooth_type (incisor, canine, premolar or molar): the "
        "template to align to the scan");
  }
  if (FLAGS_out.empty()) return Fail("--out is required");
  // The name is part of the mesh files' names.
  if (FLAGS_name.empty() ||
      FLAGS_name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                   "0123456789_-") != std::string::npos) {
    return Fail("--name=" + FLAGS_name + ": expected letters, digits, '_' or '-' (e.g. 11)");
  }
  if (FLAGS_tooth_type != "incisor" && FLAGS_tooth_type != "canine" &&
      FLAGS_tooth_type != "premolar" && FLAGS_tooth_type != "molar") {
    return Fail("--tooth_type=" + FLAGS_tooth_type +
                ": expected incisor, canine, premolar or molar");
  }
  if (!(FLAGS_mode_distance > 0)) {
    return Fail("--mode_distance=" + std::to_string(FLAGS_mode_distance) + ": must be > 0 mm");
  }
  if (!(FLAGS_weld_tolerance >= 0)) {
    return Fail("--weld_tolerance=" + std::to_string(FLAGS_weld_tolerance) + ": must be >= 0");
  }
  PrepareOptions options;
  options.clearance_mm = FLAGS_clearance;
  options.scale = FLAGS_scale;
  options.weld_tolerance_mm = FLAGS_weld_tolerance;

  std::string error;
  PreparedTooth prepared;
  ToothType type = ToothType::kCentralIncisor;
  TemplateToothType(FLAGS_tooth_type, &type);  // checked above
  ScannedTooth scanned;
  if (from_scan) {
    ScanOptions so;
    so.prepare = options;
    so.close_holes = FLAGS_close_holes;
    if (!PrepareToothFromScan(FLAGS_outer_scan, type, so, &scanned, &error)) return Fail(error);
    prepared.outer = scanned.outer;
    prepared.core = scanned.core;
    prepared.report = scanned.inset;
  } else if (!PrepareToothFromSolids(FLAGS_enamel_solid, FLAGS_dentin_solid, FLAGS_pulp_solid,
                                     options, &prepared, &error)) {
    return Fail(error);
  }
  const std::string& source = from_scan ? FLAGS_outer_scan : FLAGS_dentin_solid;
  // The scene loader's own nesting test, before anything is written.
  if (!IsNestedInside(prepared.core, prepared.outer, &error)) {
    return Fail("the prepared dentin is not inside the outer surface: " + error, 1);
  }
  Tooth tooth;
  tooth.name = FLAGS_name;
  tooth.enamel_mesh_file = "meshes/" + FLAGS_name + "_enamel.obj";
  tooth.dentin_mesh_file = "meshes/" + FLAGS_name + "_dentin.obj";
  tooth.enamel = LiteratureEnamel();
  tooth.dentin = LiteratureDentin();
  tooth.surface.eta = kEnamelEta;
  tooth.surface.absorption = Rgb::Ones();
  tooth.enamel_mesh = prepared.outer;
  tooth.dentin_mesh = prepared.core;
  ModeReport mode_report;
  if (FLAGS_modes) {
    DentinModeOptions mo;
    mo.distance_mm = FLAGS_mode_distance;
    mo.clearance_mm = FLAGS_clearance;
    mo.crown_wider_mesiodistally = FLAGS_tooth_type == "incisor";
    std::array<TriangleMesh, 3> modes;
    if (!MakeDentinModes(prepared.outer, prepared.core, mo, &modes, &mode_report, &error,
                         from_scan ? &scanned.scan.frame : nullptr)) {
      return Fail(source + ": dentin modes: " + error);
    }
    static const char* kModeNames[3] = {"buccal", "proximal", "occlusal"};
    for (int k = 0; k < 3; ++k) {
      tooth.dentin_mode_files.push_back("meshes/" + FLAGS_name + "_dentin_" + kModeNames[k] +
                                        ".obj");
      tooth.dentin_modes.push_back(modes[k]);
    }
  }

  const std::string& dir = FLAGS_out;
  // The scene to merge into, read (and its description checked) before anything is written.
  Scene merged;
  bool replaced = false;
  SceneLoadOptions load;
  load.load_photos = false;
  if (!FLAGS_into.empty()) {
    if (!LoadRebased(FLAGS_into, dir, &merged, &error)) return Fail(error);
    for (Tooth& t : merged.teeth) {
      if (t.name == tooth.name) {
        t = tooth;
        replaced = true;
      }
    }
    if (!replaced) merged.teeth.push_back(tooth);
    SceneLoadOptions description_only = load;
    description_only.load_meshes = false;
    Scene validated;
    if (!ParseScene(SceneToJson(merged), FLAGS_into + " with tooth " + tooth.name, dir,
                    description_only, &validated, &error)) {
      return Fail(error);
    }
  }
  if (!MakeDirectories(dir + "/meshes", &error)) return Fail(error, 1);
  if (!WriteObj(ResolvePath(dir, tooth.enamel_mesh_file), tooth.enamel_mesh, &error) ||
      !WriteObj(ResolvePath(dir, tooth.dentin_mesh_file), tooth.dentin_mesh, &error)) {
    return Fail(error, 1);
  }
  for (size_t k = 0; k < tooth.dentin_modes.size(); ++k) {
    if (!WriteObj(ResolvePath(dir, tooth.dentin_mode_files[k]), tooth.dentin_modes[k], &error)) {
      return Fail(error, 1);
    }
  }
  Scene single;
  single.teeth.push_back(tooth);
  const Json entry = Json::parse(SceneToJson(single))["teeth"][0];
  // The validator on the files as written: the scene a user pastes this entry into loads.
  Scene check;
  if (!ParseScene(SceneToJson(single), dir + "/tooth.json", dir, load, &check, &error)) {
    return Fail("the prepared tooth fails the scene validator: " + error, 1);
  }
  const Json report = ReportJson(prepared.report, options, FLAGS_modes ? &mode_report : nullptr,
                                 from_scan ? &scanned.scan : nullptr, type);
  if (!WriteFileAtomic(dir + "/tooth.json", entry.dump(2) + "\n", &error) ||
      !WriteFileAtomic(dir + "/prepare_report.json", report.dump(2) + "\n", &error)) {
    return Fail(error, 1);
  }
  if (!FLAGS_into.empty()) {
    // With every mesh (the scene's and the new tooth's), as ivory_render will read it.
    Scene validated;
    if (!ParseScene(SceneToJson(merged), dir + "/scene.json", dir, load, &validated, &error)) {
      return Fail("the merged scene fails the scene validator: " + error);
    }
    if (!WriteScene(dir + "/scene.json", merged, &error)) return Fail(error, 1);
    std::fprintf(stderr, "ivory_prepare: %s tooth %s in %s: wrote %s/scene.json\n",
                 replaced ? "replaced" : "added", tooth.name.c_str(), FLAGS_into.c_str(),
                 dir.c_str());
  }
  const PrepareReport& r = prepared.report;
  if (from_scan) {
    const ScanReport& s = scanned.scan;
    const TemplateAlignment& a = s.alignment;
    std::fprintf(stderr,
                 "ivory_prepare: scan %d triangles, %d opening(s) closed (%d open edges); the %s "
                 "template aligned in %d ICP iterations (best of %d initial orientations): RMS "
                 "%.4f mm (scan to template %.4f, template to scan %.4f), scales %.4f / %.4f / "
                 "%.4f (mesio-distal / axial / labio-lingual); its dentin cut at the opening: "
                 "%d -> %d triangles, %d vertices pulled in (max %.4f mm outside)\n",
                 s.scan_triangles, s.holes_closed, s.open_edges, ToothTypeName(type), a.iterations,
                 a.candidates_tried, a.rms_mm, a.rms_scan_to_template_mm, a.rms_template_to_scan_mm,
                 a.scale.x(), a.scale.y(), a.scale.z(), s.template_dentin_triangles,
                 s.cut_dentin_triangles, s.dentin_vertices_outside, s.dentin_max_outside_mm);
  }
  char pulp[64];
  std::snprintf(pulp, sizeof pulp, "; pulp filled %.3f mm^3", r.pulp_volume_mm3);
  const std::string outer_note =
      from_scan ? "the closed scan"
                : std::to_string(r.junction_face_pairs) + " junction face pairs removed";
  std::fprintf(stderr,
               "ivory_prepare: outer surface %d triangles (%s), dentin core %d triangles (%d "
               "vertices merged at folds); %d of %d dentin vertices moved (max %.4f mm, mean "
               "%.4f mm) for a clearance of %.4g mm: least enamel thickness %.4f -> %.4f mm, "
               "largest increase %.4f mm; dentin volume %.3f -> %.3f mm^3 (%+.3f, %.2f%%%s)\n",
               prepared.outer.num_triangles(), outer_note.c_str(), prepared.core.num_triangles(),
               r.vertices_merged, r.vertices_moved, r.dentin_vertices, r.max_displacement_mm,
               r.mean_displacement_mm, options.clearance_mm, r.min_thickness_before_mm,
               r.min_thickness_after_mm, r.max_thickness_increase_mm, r.dentin_filled_volume_mm3,
               r.dentin_core_volume_mm3, r.dentin_core_volume_mm3 - r.dentin_filled_volume_mm3,
               100 * (r.dentin_core_volume_mm3 / r.dentin_filled_volume_mm3 - 1),
               from_scan ? "" : pulp);
  if (FLAGS_modes) {
    std::fprintf(stderr,
                 "ivory_prepare: dentin modes: weight 1 moves the crown by %.3f / %.3f / %.3f mm "
                 "(buccal / proximal / occlusal); the validator accepts the corners and face "
                 "centres of [-%g, %g]^3\n",
                 mode_report.max_displacement_mm[0], mode_report.max_displacement_mm[1],
                 mode_report.max_displacement_mm[2], mode_report.weight_bound,
                 mode_report.weight_bound);
  }
  if (r.dentin_genus > 0) {
    std::fprintf(stderr,
                 "ivory_prepare: warning: %s has %d tunnel(s) through it (a root canal open at "
                 "the apex?); they are kept, not filled, and render as holes in the tooth\n",
                 FLAGS_dentin_solid.c_str(), r.dentin_genus);
  }
  std::fprintf(stderr, "ivory_prepare: wrote %s/tooth.json and %s/prepare_report.json\n",
               dir.c_str(), dir.c_str());
  return 0;
}

}  // namespace
}  // namespace ivory

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "ivory_prepare --enamel_solid=FILE --dentin_solid=FILE [--pulp_solid=FILE] --out=DIR "
      "[--name=11] [--tooth_type=incisor] [--clearance=0.05] [--into=scene.json]: a tooth of an "
      "ivory scene from segmented solids; or ivory_prepare --outer_scan=FILE "
      "--tooth_type=incisor|canine|premolar|molar [--close_holes] --out=DIR ...: from an outer "
      "scan of the crown; or ivory_prepare --opencv_calibration=FILE[,FILE...] "
      "[--camera_name=NAME] | --colmap_model=DIR [--scale_to_mm=S] [--undistort_photos=FILES] "
      "--out=DIR: cameras (DIR/cameras.json) from OpenCV FileStorage YAML/XML/JSON or COLMAP "
      "text models, and photos undistorted to their pinholes; or ivory_prepare --assemble "
      "--cameras=cameras.json --lights=lights.json --teeth=tooth.json --photos=FILES "
      "[--masks=FILES] --out=DIR: DIR/scene.json.");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  if (FLAGS_assemble) {
    return ivory::RunSceneAssembly({FLAGS_cameras, FLAGS_lights, FLAGS_teeth, FLAGS_gums,
                                    FLAGS_diffuse, FLAGS_photos, FLAGS_masks, FLAGS_photo_pairs,
                                    FLAGS_render_settings, FLAGS_out});
  }
  // --photos / --light_positions: photo_preparation_main.cc (issue 18).
  if (ivory::PhotoPreparationRequested()) return ivory::PhotoPreparationMain();
  return ivory::Main();
}
