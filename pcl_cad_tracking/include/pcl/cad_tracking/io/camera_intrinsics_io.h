#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>

#include <cstddef>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief Largest calibration file any reader below opens, in bytes (1 MiB). Calibration files are a few kB; the cap
 * keeps a wrong path (a video, a point cloud) from being parsed, and bounds the work of every parser. */
constexpr std::size_t max_calibration_file_bytes = std::size_t{1} << 20;

/** \brief Deepest element nesting of an XML calibration file (ViSP, OpenCV). boost::property_tree's XML parser
 * (rapidxml) recurses once per level without a limit and overflows the stack at 50,000 levels (a 350 kB file);
 * calibration files nest 3 to 5 levels. Checked by a scan of our own before that parser runs. */
constexpr int max_calibration_xml_depth = 256;

// YAML and JSON nesting is bounded by yaml-cpp's own guard (YAML::DepthGuard), whose YAML::DeepRecursion is
// reported as "nested too deeply"; the depth it allows and the cost of the duplicate-key checks are measured in
// docs/RELIABILITY.md.

// Every reader below:
// - reads regular files of at most max_calibration_file_bytes (calibration files are a few kB; anything larger, a
//   directory, a device such as /dev/zero or a pipe is an InputError before parsing starts);
// - rejects NaN, infinities and non-numeric text where a number belongs with an InputError naming the file and
//   the key (and the line where the format has lines and the parser reports one);
// - returns intrinsics that passed CameraIntrinsics::validate() (otherwise an InputError naming the file);
// - takes cx and cy as they are: ROS, OpenCV, librealsense, Open3D and ViSP all put pixel centres at integer
//   coordinates, as this project does (see CameraIntrinsics), so there is no half-pixel shift;
// - maps distortion only where it is exactly BrownConradyDistortion (k1, k2, p1, p2, k3 in OpenCV's meaning);
//   any other model with non-zero coefficients is an InputError naming the model, never an approximation;
// - leaves depth_scale_m_per_unit at CameraIntrinsics' default (0.001) unless the format states it (only the ROS
//   YAML extension `depth_scale_m_per_unit` does).

/** \brief Reads the calibration YAML that ROS writes (camera_calibration, camera_calibration_parsers,
 * camera_info_manager): `image_width`, `image_height`, `camera_name`, `camera_matrix`, `distortion_model`,
 * `distortion_coefficients`, `rectification_matrix`, `projection_matrix`.
 *
 * The file is parsed by yaml-cpp, so any valid YAML 1.2 spelling of the document is read: block or flow sequences
 * (PyYAML's default `data:\n- 525.0\n- 0.0` as well as `data: [525.0, 0.0]`), comments, `%YAML` directives,
 * `---` / `...` markers, anchors and aliases, quoted keys. Numbers must be plain YAML scalars (integers or floats;
 * a quoted "525" is a string and rejected). Tabs in indentation, duplicate keys and several documents are errors,
 * as the YAML specification makes them.
 *
 * Each matrix is a mapping `{rows, cols, data: [row-major values]}`.
 * - Required: `image_width`, `image_height`, `camera_matrix` (3 x 3, of the form [fx 0 cx; 0 fy cy; 0 0 1]) and
 *   `distortion_coefficients`.
 * - `distortion_model`: `plumb_bob` (1 x 5: k1, k2, p1, p2, k3, which is exactly BrownConradyDistortion), or
 *   `rational_polynomial` (1 x 8) when its k4, k5, k6 are all zero (then it is plumb_bob). When the key is absent
 *   the model is plumb_bob, as camera_calibration_parsers itself assumes for older files. Any other model
 *   (equidistant, rational_polynomial with non-zero k4..k6, ...) is an InputError rather than a silent
 *   approximation.
 * - Optional, checked for shape when present, otherwise unused: `camera_name`, `rectification_matrix` (3 x 3) and
 *   `projection_matrix` (3 x 4). The intrinsics come from `camera_matrix` and `distortion_coefficients`, which
 *   describe the raw image the depth sensor delivers.
 * - Optional, not part of ROS: `depth_scale_m_per_unit`, metres per raw unit of the sensor's 16-bit depth images
 *   (0.001 for most sensors, 0.0002 for TUM RGB-D); when absent CameraIntrinsics' default (0.001) stays. ROS tools
 *   ignore unknown keys, so files carrying it remain usable there.
 * - Other keys are skipped.
 *
 * ROS puts pixel centres at integer coordinates, as this project does, so cx and cy are taken as they are.
 *
 * \param[in] path the YAML file
 * \return validated intrinsics (CameraIntrinsics::validate())
 * \throws InputError naming the file and, where yaml-cpp reports one, the line: missing, empty or oversized file,
 *         YAML syntax errors, missing keys, values of the wrong type (e.g. a mapping where a sequence belongs),
 *         matrices of the wrong size, non-numeric or non-finite values, unsupported distortion models and
 *         intrinsics that fail validate() */
CameraIntrinsics loadRosCameraInfoYaml(const std::string& path);

/** \brief Writes `intrinsics` in the layout ROS' camera_calibration_parsers writes, plus `depth_scale_m_per_unit`.
 *
 * Numbers are written with the fewest digits that read back to the identical double, so a save / load round trip
 * is exact. The rectification matrix is the identity and the projection matrix is [K | 0], as for any monocular
 * camera.
 * \param[in] path the YAML file to create or overwrite
 * \param[in] intrinsics the intrinsics to write; must pass CameraIntrinsics::validate()
 * \param[in] camera_name the `camera_name` entry (ROS matches it against the driver's camera name)
 * \throws std::invalid_argument when `intrinsics` fail validate() or `camera_name` holds a line break
 * \throws std::runtime_error when the file cannot be written */
void saveRosCameraInfoYaml(const std::string& path, const CameraIntrinsics& intrinsics,
                           const std::string& camera_name = "depth");

/** \brief Reads an OpenCV FileStorage camera file, YAML or XML (chosen by content: XML when it starts with '<'), as
 * OpenCV's calibration samples write it (samples/cpp/calibration.cpp, the camera_calibration tutorial).
 *
 * YAML: FileStorage's first line `%YAML:1.0` is not valid YAML 1.2 and is dropped before yaml-cpp parses the rest
 * (line numbers stay those of the file). Matrices are `!!opencv-matrix` mappings `{rows, cols, dt, data: [...]}`
 * (row-major). FileStorage's JSON (`"type_id": "opencv-matrix"`) has the same structure and is read the same way.
 * XML: `<opencv_storage>` holding `<camera_matrix type_id="opencv-matrix"><rows/><cols/><dt/><data>values
 * separated by whitespace</data></camera_matrix>`; scalars are elements with text.
 *
 * Keys (case-sensitive, as the samples of different OpenCV versions spell them):
 * - camera matrix and distortion, one pair of: `camera_matrix` / `distortion_coefficients` (calibration.cpp and
 *   camera_calibration.cpp), `cameraMatrix` / `distCoeffs`, `Camera_Matrix` / `Distortion_Coefficients` (the
 *   OpenCV 2.4 tutorial), `M1` / `D1` (the first camera of stereo_calib's intrinsics.yml). Several pairs in one
 *   file are an InputError (ambiguous).
 * - The camera matrix is 3 x 3 of the form [fx 0 cx; 0 fy cy; 0 0 1].
 * - Distortion: a 1 x N or N x 1 matrix in OpenCV's order k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tau_x,
 *   tau_y]]]]. N = 0 (no distortion), 4 (k3 = 0) or 5 are read as they are; N = 8, 12 or 14 only when every
 *   coefficient past k3 is zero (older samples allocate 8 and fix k4..k6 at 0), otherwise an InputError names the
 *   non-zero coefficient and the model it belongs to (rational, thin prism, tilted sensor).
 * - `fisheye_model` (camera_calibration.cpp), when present and non-zero: an InputError, the coefficients are then
 *   OpenCV's fisheye (Kannala-Brandt) model.
 * - Size: `image_width` / `image_height` (or the 2.4 tutorial's `image_Width` / `image_Height`), or
 *   `image_size: [w, h]`; stereo_calib's intrinsics.yml has none, then `width` and `height` give it.
 * - Every other key (`calibration_time`, `nr_of_frames`, `avg_reprojection_error`, `extrinsic_parameters`, ...)
 *   is skipped.
 *
 * OpenCV puts pixel centres at integer coordinates, as this project does: cx and cy are taken as they are.
 *
 * \param[in] path the OpenCV YAML (.yml / .yaml), XML or JSON file
 * \param[in] width image width in pixels for files without a size; otherwise it must match (0 = from the file)
 * \param[in] height image height in pixels, likewise
 * \return validated intrinsics (CameraIntrinsics::validate())
 * \throws InputError naming the file (and the line for YAML errors): malformed file, missing or ambiguous keys,
 *         matrices of the wrong shape, non-numeric or non-finite values, unsupported distortion, no size known,
 *         a size that contradicts the file, intrinsics that fail validate()
 * \throws std::invalid_argument when `width` or `height` is negative */
CameraIntrinsics loadOpenCvCameraFile(const std::string& path, int width = 0, int height = 0);

/** \brief Reads RealSense intrinsics of one stream (by default "Depth"), either as text printed by
 * `rs-enumerate-devices -c` or as JSON (chosen by content: JSON when it starts with '{' or '[').
 *
 * (a) rs-enumerate-devices -c text (layout of librealsense's tools/enumerate-devices): blocks
 *     ` Intrinsic of "Depth" / 640x480 / {Z16}` followed by lines `  Width:`, `  Height:`, `  PPX:`, `  PPY:`,
 *     `  Fx:`, `  Fy:`, `  Distortion:`, `  Coeffs:` (five numbers) and, in newer versions, `  FOV (deg):`, each key
 *     padded and followed by a tab; a block ends at a blank line. `Intrinsic NOT available!` blocks, motion
 *     intrinsics, extrinsics and device information are skipped. The block of `stream_name` whose size is
 *     `width` x `height` is taken; with width = height = 0 the stream must have a single size in the file (several
 *     sizes are an InputError listing them: pass the size to pick one). A size the file lacks is an InputError
 *     listing the sizes it has.
 * (b) JSON, any of:
 *     - the fields of rs2_intrinsics / pyrealsense2.intrinsics: `{"width", "height", "ppx", "ppy", "fx", "fy",
 *       "model", "coeffs": [5 values]}`; `model` is rs2_distortion_to_string's name ("Brown Conrady", "Inverse
 *       Brown Conrady", "None", ...), pyrealsense2's enum name ("distortion.brown_conrady") or the rs2_distortion
 *       integer (0 none, 1 modified, 2 inverse, 3 ftheta, 4 brown, 5 kannala_brandt4); `coeffs` absent = zero;
 *       `model` may be absent only when the coefficients are zero;
 *     - librealsense's DDS stream intrinsics (realdds, "stream-options" in its ICD): `{"width", "height",
 *       "principal-point": [x, y], "focal-length": [x, y], "model": "brown" (default) | "none" | "inverse-brown" |
 *       "modified-brown", "coefficients": [5 values] (absent = zero)}`;
 *     - realdds' legacy array `[width, height, ppx, ppy, fx, fy, model (rs2_distortion integer), c0..c4]`;
 *     each either at the top level or nested in objects up to four levels deep (e.g. under "depth",
 *     "intrinsics" or a whole stream-options message). When several are present, those of `width` x `height` are
 *     kept, then those whose key (or "stream-name") names `stream_name` (case-insensitive); more than one left is
 *     an InputError listing them.
 *
 * Distortion (librealsense's rs2_distortion): "Brown Conrady" coefficients are k1, k2, p1, p2, k3 of
 * BrownConradyDistortion. "None" needs zero coefficients. "Inverse Brown Conrady" (coefficients map distorted to
 * undistorted points) and "Modified Brown Conrady" (tangential terms applied to radially distorted points) are
 * exact only with all coefficients zero, which is what D400 depth streams report; non-zero ones are an
 * InputError naming the model. "Ftheta" and "Kannala Brandt4" are never pinhole and always an InputError.
 * librealsense puts pixel centres at integer coordinates (its align processing block maps "the top-left corner
 * of the depth pixel" (x, y) as (x - 0.5, y - 0.5)), so cx = ppx, cy = ppy with no shift. Neither layout holds a
 * depth scale (D400: 0.001 m, CameraIntrinsics' default).
 *
 * \param[in] path the text or JSON file
 * \param[in] width image width in pixels to pick a block / object; 0 = any
 * \param[in] height image height in pixels, likewise
 * \param[in] stream_name the stream whose intrinsics are wanted, as librealsense names it ("Depth", "Color",
 *            "Infrared 1", ...)
 * \return validated intrinsics (CameraIntrinsics::validate())
 * \throws InputError naming the file (and the line where there is one): no block or object of the stream and
 *         size, ambiguous choices, missing or non-numeric fields, a block whose Width / Height contradict its
 *         header, unsupported distortion, intrinsics that fail validate()
 * \throws std::invalid_argument when `width` or `height` is negative */
CameraIntrinsics loadRealSenseIntrinsics(const std::string& path, int width = 0, int height = 0,
                                         const std::string& stream_name = "Depth");

/** \brief Reads the JSON that Open3D's `o3d.io.write_pinhole_camera_intrinsic` writes for a PinholeCameraIntrinsic:
 * `{"width": 640, "height": 480, "intrinsic_matrix": [fx, 0, 0, 0, fy, 0, cx, cy, 1]}`.
 *
 * `intrinsic_matrix` holds K's nine values in column-major order (Open3D writes Eigen's coefficients in storage
 * order, Eigen::Matrix3d being column-major); a matrix written row-major ([fx, 0, cx, 0, fy, cy, 0, 0, 1]) is
 * an InputError saying so rather than a transposed camera. The same object nested as `"intrinsic"` (what
 * `write_pinhole_camera_parameters` writes for PinholeCameraParameters) is read too. The format has no distortion
 * (zero) and no depth scale (CameraIntrinsics' default). Open3D back-projects pixel (u, v) as (u - cx) / fx, so
 * pixel centres are at integer coordinates, as here: cx and cy are taken as they are.
 *
 * \param[in] path the JSON file
 * \param[in] width image width in pixels; if non-zero it must match the file's
 * \param[in] height image height in pixels, likewise
 * \return validated intrinsics (CameraIntrinsics::validate())
 * \throws InputError naming the file (and the line where the JSON parser reports one): malformed JSON, missing
 *         keys, values of the wrong type, a matrix that is not [fx 0 cx; 0 fy cy; 0 0 1] stored column-major,
 *         non-numeric or non-finite values, a size that contradicts `width` x `height`, intrinsics that fail
 *         validate()
 * \throws std::invalid_argument when `width` or `height` is negative */
CameraIntrinsics loadOpen3dIntrinsicJson(const std::string& path, int width = 0, int height = 0);

/** \brief Which of the two models in a vpXmlParserCamera file loadVispCameraXml() takes when both are there. */
enum class VispCameraModel {
  without_distortion, ///< `perspectiveProjWithoutDistortion`: px, py, u0, v0
  with_distortion     ///< `perspectiveProjWithDistortion`: px, py, u0, v0, kud, kdu
};

/** \brief Reads ViSP camera parameters from either of the two XML layouts ViSP uses.
 *
 * (a) vpXmlParserCamera files: `<root><camera>` with `<name>`, `<image_width>`, `<image_height>` and one or more
 *     `<model>` elements, each with a `<type>` and its parameters. When several `<camera>` elements are present the
 *     one whose size matches `width` x `height` is taken. The model `preferred` is used when present, the other one
 *     otherwise; model types this project cannot represent (e.g. Kannala-Brandt) are skipped, and a file with
 *     nothing else is an InputError.
 * (b) model-based-tracker configuration files: `<conf>...<camera><px/><py/><u0/><v0/></camera>...</conf>`, which
 *     carry no image size and no distortion.
 *
 * Conventions (from ViSP's vpCameraParameters and vpMeterPixelConversion):
 * - Projection: u = u0 + px x, v = v0 + py y for normalized coordinates (x, y) = (X / Z, Y / Z). ViSP puts pixel
 *   centres at integer coordinates (vpImage's sub-pixel getValue() returns pixel (i, j) itself at integer (i, j),
 *   and the depth trackers back-project pixel (i, j) from (u, v) = (j, i)), which is this project's convention:
 *   fx = px, fy = py, cx = u0, cy = v0, with no half-pixel shift.
 * - Distortion: ViSP has one radial term per direction. From undistorted to distorted,
 *   x_d = x (1 + kud (x^2 + y^2)), u = u0 + px x_d; that is Brown-Conrady with k1 = kud and k2 = p1 = p2 = k3 = 0,
 *   and the mapping is exact. The opposite direction, x = x_d (1 + kdu (x_d^2 + y_d^2)), is ViSP's separately
 *   calibrated approximation of the inverse; BrownConradyDistortion::undistort() inverts k1 numerically instead, so
 *   kdu is read (it must be a number) but not used.
 *
 * ViSP's files hold no depth scale; depth_scale_m_per_unit keeps CameraIntrinsics' default (0.001), and the scale of
 * ViSP's depth images is passed to loadVispDepthBin() directly.
 *
 * \param[in] path the XML file
 * \param[in] width image width in pixels for files without one (layout b), or to pick a `<camera>`; 0 = from file
 * \param[in] height image height in pixels, likewise
 * \param[in] preferred which model to take from a layout (a) file holding both
 * \return validated intrinsics (CameraIntrinsics::validate())
 * \throws InputError naming the file: missing or malformed XML (with the line), XML nested deeper than 256
 *         elements, missing or non-numeric elements, no image size given for a file without one, a size that
 *         contradicts the file, intrinsics that fail validate() */
CameraIntrinsics loadVispCameraXml(const std::string& path, int width = 0, int height = 0,
                                   VispCameraModel preferred = VispCameraModel::without_distortion);

/** \brief Reads intrinsics from any of the formats above, choosing the reader by extension (case-insensitive) and
 * content:
 * - `.yaml` / `.yml`: loadOpenCvCameraFile() when the first line starts with `%YAML:` (FileStorage's header) or
 *   the text holds `!!opencv-matrix`, otherwise loadRosCameraInfoYaml();
 * - `.xml`: loadOpenCvCameraFile() when the root element is `<opencv_storage>`, otherwise loadVispCameraXml();
 * - `.json`: loadOpen3dIntrinsicJson() when an `intrinsic_matrix` key is at the top level or under `intrinsic`,
 *   loadOpenCvCameraFile() when the text holds `opencv-matrix`, otherwise loadRealSenseIntrinsics() ("Depth");
 * - `.txt`, or any other extension when the text holds `Intrinsic of "`: loadRealSenseIntrinsics() ("Depth").
 *
 * When `width` and `height` are non-zero and the file states a size, a mismatch is an InputError naming both.
 * \param[in] path the calibration file
 * \param[in] width image width in pixels for formats without one, or to pick among several; 0 = from the file
 * \param[in] height image height in pixels, likewise
 * \throws InputError for an unknown format (naming the file and listing the formats accepted) and for everything
 *         the format's loader rejects
 * \throws std::invalid_argument when `width` or `height` is negative */
CameraIntrinsics loadCameraIntrinsics(const std::string& path, int width = 0, int height = 0);

} // namespace cad_tracking
} // namespace pcl
