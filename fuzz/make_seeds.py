#!/usr/bin/env python3
"""Regenerates fuzz/corpus/<target>/ (the committed seed corpora) from the repository's test data, ViSP's Debian data
(visp-images-data, when installed) and a few small files written here for layouts the test data lacks (binary STL,
binary PLY, 16-bit PNG, legacy / DDS RealSense JSON, ...). Run from anywhere: python3 fuzz/make_seeds.py.
Keeps each file small; the largest ViSP depth frames (600 kB) are cropped."""
import os
import shutil
import struct
import sys
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = os.path.join(ROOT, "fuzz", "corpus")
TEST = os.path.join(ROOT, "test", "data")
VISP = "/usr/share/visp-images-data/ViSP-images"
MAX_SEED_BYTES = 64 * 1024


def out(target, name, data):
    folder = os.path.join(CORPUS, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def copy(target, path, name=None):
    if not os.path.isfile(path) or os.path.getsize(path) > MAX_SEED_BYTES:
        return
    with open(path, "rb") as f:
        out(target, name or os.path.basename(path), f.read())


def png16(width, height, values, bit_depth=16, color_type=0):
    rows = b""
    if bit_depth == 16:
        for v in range(height):
            rows += b"\0" + b"".join(struct.pack(">H", values[v * width + u]) for u in range(width))
    else:
        channels = {0: 1, 2: 3}[color_type]
        rows = b"".join(b"\0" + bytes([(u * 40) % 256] * channels * width) for u in range(height))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")


def crop_visp_bin(path, u0, v0, width, height):
    with open(path, "rb") as f:
        data = f.read()
    h, w = struct.unpack("<II", data[:8])
    pixels = struct.unpack("<%dH" % (h * w), data[8 : 8 + 2 * h * w])
    crop = [pixels[(v0 + v) * w + u0 + u] for v in range(height) for u in range(width)]
    return struct.pack("<II", height, width) + struct.pack("<%dH" % len(crop), *crop), crop


def main():
    if os.path.isdir(CORPUS):
        shutil.rmtree(CORPUS)
    models = os.path.join(TEST, "models")
    reliability = os.path.join(TEST, "reliability")

    # --- CAD models ------------------------------------------------------------------------------------------------
    for ext in ("ply", "obj", "stl", "vtk", "vtp", "wrl", "cao"):
        target = "fuzz_cad_" + ext
        for folder in (models, reliability, os.path.join(models, "includes")):
            for name in sorted(os.listdir(folder)):
                if name.endswith("." + ext):
                    copy(target, os.path.join(folder, name))
    for name in ("dia28.cao", "dia29.cao"):  # the leaf of the include diamond and one level above (loads dia29)
        copy("fuzz_cad_cao", os.path.join(reliability, "cao_include_diamond", name))
    for rel in ("mbt-depth/Castle-simu/Models/chateau.cao", "mbt-depth/Castle-simu/Models/cube.cao",
                "mbt-depth/castel/chateau_parts/chateau_tower.cao", "mbt-depth/castel/chateau_parts/chateau_floor.cao",
                "mbt-depth/castel/chateau_parts/chateau_slope.cao", "mbt/cube_and_cylinder.cao",
                "mbt-cao/cylinder_cao_model_windows_line_ending.cao"):
        copy("fuzz_cad_cao", os.path.join(VISP, rel), "visp_" + rel.replace("/", "_"))
    for rel in ("mbt-depth/Castle-simu/Models/chateau.wrl", "mbt-depth/castel/chateau_gantry.wrl", "mbt/cube.wrl",
                "mbt/cube_and_cylinder.wrl"):
        copy("fuzz_cad_wrl", os.path.join(VISP, rel), "visp_" + rel.replace("/", "_"))
    out("fuzz_cad_cao", "load_with_placement.cao",
        'V1\nload("parts/square.cao", t=[0.1; 0.2, 0.3], tu=[0; 0; 90 deg]) # placed\n'
        'load("chateau_parts/chateau_tower.cao", t=[0;0;0], tu=[0.1;0.2;0.3])\n'
        '3\n0 0 0\n1 0 0\n0 1 0\n3\n0 1\n1 2\n2 0 name=edge\n0\n1\n3 0 1 2 name=tri useLod=true\n'
        '1\n0 1 0.05\n1\n0.2 0 1 2\n')

    cube_v = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    cube_t = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (2, 3, 7), (2, 7, 6), (1, 2, 6),
              (1, 6, 5), (0, 4, 7), (0, 7, 3)]
    # Binary little- and big-endian PLY with extra properties (the test data has ASCII only).
    for endian, fmt in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
        header = ("ply\nformat %s 1.0\ncomment fuzz seed\nelement vertex 8\nproperty float x\nproperty float y\n"
                  "property float z\nproperty uchar red\nelement face 12\nproperty list uchar int vertex_indices\n"
                  "end_header\n" % endian).encode()
        body = b"".join(struct.pack(fmt + "fffB", *v, 7) for v in cube_v)
        body += b"".join(struct.pack(fmt + "Biii", 3, *t) for t in cube_t)
        out("fuzz_cad_ply", "cube_%s.ply" % endian, header + body)
    # Binary STL (the test data has ASCII).
    stl = b"fuzz seed binary stl".ljust(80, b"\0") + struct.pack("<I", len(cube_t))
    for t in cube_t:
        stl += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *cube_v[i]) for i in t) + b"\0\0"
    out("fuzz_cad_stl", "cube_binary.stl", stl)
    # OBJ with quads, negative (relative) indices, texture / normal indices, lines and points.
    out("fuzz_cad_obj", "quads_relative.obj",
        "# quads\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf -4/1/1 -3/1/1 -2/1/1 -1/1/1\n"
        "v 0 0 1\nf 1//1 2//1 5//1\nl 1 2 3\np 4\ng group\ns off\no object\n")
    # Legacy VTK: 5.1 OFFSETS / CONNECTIVITY layout with strips, and a binary one.
    out("fuzz_cad_vtk", "strips_offsets_5_1.vtk",
        "# vtk DataFile Version 5.1\nfuzz seed\nASCII\nDATASET POLYDATA\nPOINTS 5 float\n0 0 0 1 0 0 0 1 0 1 1 0 2 0 0\n"
        "TRIANGLE_STRIPS 2 4\nOFFSETS vtktypeint64\n0 4\nCONNECTIVITY vtktypeint64\n0 1 2 3\n"
        "POLYGONS 2 3\nOFFSETS vtktypeint64\n0 3\nCONNECTIVITY vtktypeint64\n1 4 3\n"
        "LINES 2 2\nOFFSETS vtktypeint64\n0 2\nCONNECTIVITY vtktypeint64\n0 4\n"
        "POINT_DATA 5\nSCALARS s float 1\nLOOKUP_TABLE default\n1 2 3 4 5\nCELL_DATA 3\nFIELD f 1\nc 1 3 float\n1 2 3\n")
    pts = b"".join(struct.pack(">3f", *v) for v in cube_v)
    polys = b"".join(struct.pack(">4i", 3, *t) for t in cube_t)
    out("fuzz_cad_vtk", "cube_binary.vtk",
        b"# vtk DataFile Version 3.0\nbinary cube\nBINARY\nDATASET POLYDATA\nPOINTS 8 float\n" + pts +
        b"\nPOLYGONS 12 48\n" + polys + b"\n")

    # --- Depth frames ----------------------------------------------------------------------------------------------
    for name in sorted(os.listdir(reliability)):
        for ext in ("pcd", "png", "bin"):
            if name.endswith("." + ext):
                copy("fuzz_depth_" + ext, os.path.join(reliability, name))
    seq = os.path.join(TEST, "sequences", "pcd_natural_order")
    for name in sorted(os.listdir(seq)):
        copy("fuzz_depth_pcd", os.path.join(seq, name))
    w, h = 4, 3
    zs = [0.5 + 0.01 * i if i % 5 else float("nan") for i in range(w * h)]
    ascii_pts = "".join("%g %g %g\n" % (0.1 * (i % w), 0.1 * (i // w), z) for i, z in enumerate(zs))
    out("fuzz_depth_pcd", "xyz_ascii_4x3.pcd",
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
        "COUNT 1 1 1\nWIDTH 4\nHEIGHT 3\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 12\nDATA ascii\n" + ascii_pts)
    body = b"".join(struct.pack("<3f", 0.1 * (i % w), 0.1 * (i // w), z) + struct.pack("<I", 0xFF808080)
                    for i, z in enumerate(zs))
    out("fuzz_depth_pcd", "xyzrgba_binary_4x3.pcd",
        b"VERSION .7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 4\nHEIGHT 3\n"
        b"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 12\nDATA binary\n" + body)
    # binary_compressed with LZF literal runs only (a valid stream: control byte < 32 = run of control+1 literals).
    raw = b"".join(struct.pack("<%df" % (w * h), *[f(i) for i in range(w * h)])
                   for f in (lambda i: 0.1 * (i % w), lambda i: 0.1 * (i // w), lambda i: zs[i]))
    lzf = b""
    for start in range(0, len(raw), 32):
        piece = raw[start : start + 32]
        lzf += bytes([len(piece) - 1]) + piece
    out("fuzz_depth_pcd", "xyz_binary_compressed_4x3.pcd",
        b"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4\nHEIGHT 3\nVIEWPOINT 0 0 0 1 0 0 0\n"
        b"POINTS 12\nDATA binary_compressed\n" + struct.pack("<II", len(lzf), len(raw)) + lzf)

    castle = os.path.join(VISP, "mbt-depth", "Castle-simu", "Depth", "Depth_0001.bin")
    castel = os.path.join(VISP, "mbt-depth", "castel", "castel", "depth_image_0000.bin")
    if os.path.isfile(castle):
        data, crop = crop_visp_bin(castle, 300, 220, 32, 24)
        out("fuzz_depth_bin", "castle_simu_Depth_0001_crop32x24.bin", data)
        out("fuzz_depth_png", "castle_simu_Depth_0001_crop32x24.png", png16(32, 24, crop))
    if os.path.isfile(castel):
        data, crop = crop_visp_bin(castel, 300, 220, 16, 12)
        out("fuzz_depth_bin", "castel_depth_image_0000_crop16x12.bin", data)
        out("fuzz_depth_png", "castel_depth_image_0000_crop16x12.png", png16(16, 12, crop))
    out("fuzz_depth_bin", "tiny_2x1.bin", struct.pack("<II", 1, 2) + struct.pack("<2H", 0, 1000))
    out("fuzz_depth_png", "tiny_4x3.png", png16(4, 3, [0, 1, 2, 3, 500, 5000, 65535, 0, 7, 8, 9, 10]))
    out("fuzz_depth_png", "rgb8_4x3.png", png16(4, 3, None, bit_depth=8, color_type=2))
    out("fuzz_depth_png", "gray8_4x3.png", png16(4, 3, None, bit_depth=8, color_type=0))

    # --- Intrinsics ------------------------------------------------------------------------------------------------
    camera = os.path.join(TEST, "camera")
    for name in sorted(os.listdir(camera)):
        ext = name.rsplit(".", 1)[-1]
        target = {"yaml": "yaml", "yml": "yaml", "xml": "xml", "json": "json", "txt": "txt"}.get(ext)
        if target:
            copy("fuzz_intrinsics_" + target, os.path.join(camera, name))
    copy("fuzz_intrinsics_yaml", os.path.join(ROOT, "datasets", "castle_simu", "depth_camera.yaml"),
         "datasets_castle_simu_depth_camera.yaml")
    for rel in ("mbt-depth/Castle-simu/Config/chateau.xml", "mbt-depth/Castle-simu/Config/chateau_depth.xml",
                "mbt-depth/castel/chateau.xml", "mbt-depth/castel/chateau_depth.xml"):
        copy("fuzz_intrinsics_xml", os.path.join(VISP, rel), "visp_" + rel.replace("/", "_"))
    out("fuzz_intrinsics_json", "realdds_stream_intrinsics.json",
        '{"stream-options": {"Depth": {"intrinsics": {"width": 640, "height": 480, "principal-point": [320.5, 240.25],'
        ' "focal-length": [380.0, 380.0], "model": "brown", "coefficients": [0, 0, 0, 0, 0]}}}}\n')
    out("fuzz_intrinsics_json", "realdds_legacy_array.json",
        '{"depth": [640, 480, 320.5, 240.25, 380.0, 380.0, 4, 0.0, 0.0, 0.0, 0.0, 0.0]}\n')
    out("fuzz_intrinsics_json", "opencv_filestorage.json",
        '{\n  "image_width": 640,\n  "image_height": 480,\n  "camera_matrix": {"type_id": "opencv-matrix", "rows": 3,'
        ' "cols": 3, "dt": "d", "data": [525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0]},\n'
        '  "distortion_coefficients": {"type_id": "opencv-matrix", "rows": 1, "cols": 5, "dt": "d",'
        ' "data": [0.1, -0.2, 0.0, 0.0, 0.0]}\n}\n')

    # --- Poses -----------------------------------------------------------------------------------------------------
    copy("fuzz_pose_text", os.path.join(VISP, "mbt-depth", "Castle-simu", "CameraPose", "Camera_001.txt"),
         "visp_castle_simu_Camera_001.txt")
    copy("fuzz_pose_text", os.path.join(VISP, "mbt-depth", "castel", "depth_M_color.txt"),
         "visp_castel_depth_M_color.txt")
    copy("fuzz_pose_text", os.path.join(VISP, "mbt-depth", "castel", "chateau.0.pos"), "visp_castel_chateau.0.pos")
    out("fuzz_pose_text", "matrix_commas.txt", "1,0,0,0.25,0,1,0,0,0,0,1,0,0,0,0,1")
    out("fuzz_pose_text", "six_numbers.txt", "0.1 0.2 0.5 0 0.3 -0.2")
    out("fuzz_pose_text", "part_spec.txt", "tower.stl@1,0,0,0.25,0,1,0,0,0,0,1,0,0,0,0,1@scale=0.001")
    out("fuzz_pose_text", "part_scale_only.txt", "bracket.ply@scale=1e-3")

    # --- TUM sequence index files ----------------------------------------------------------------------------------
    sep = "\n#### groundtruth.txt ####\n"
    tum = os.path.join(reliability, "tum_with_directory_frame")
    with open(os.path.join(tum, "depth.txt")) as f:
        depth_txt = f.read().replace("depth/01.png", "depth/missing.png")
    with open(os.path.join(tum, "groundtruth.txt")) as f:
        gt = f.read()
    out("fuzz_tum_sequence", "tum_with_directory_frame.txt", depth_txt + sep + gt)
    out("fuzz_tum_sequence", "depth_only.txt", "# depth maps\n# file: 'fuzz'\n1305031102.160407 depth/00.png\n"
        "1305031102.194330 depth/00.png\n")
    out("fuzz_tum_sequence", "tum_gt_between.txt",
        "1.0 depth/00.png\n1.05 depth/00.png\n2.0 depth/00.png\n" + sep +
        "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n0.99 0 0 1 0 0 0 1\n1.04 0.1 0 1 0 0 0.7071068 "
        "0.7071068\n1.5 0 0 0 0.5 0.5 0.5 0.5\n")
    # --- Intrinsics reproducers: the yaml-cpp loop (session 9), as JSON and as YAML ---------------------------------
    loop = os.path.join(reliability, "json_malformed_flow_yaml_cpp_slow.json")
    copy("fuzz_intrinsics_json", loop)
    copy("fuzz_intrinsics_yaml", loop, "malformed_flow_yaml_cpp_loop.yaml")

    # --- ONI recordings ----------------------------------------------------------------------------------------------
    # Binary files only OpenNI2's Recorder writes, kept in fuzz/recorded/: tiny_8x6_3frames.oni is three 8 x 6 frames
    # of a TUM folder recorded with `pcl_cad_record_oni -sequence FOLDER -out FILE -fx 10 -fy 10 -cx 3.5 -cy 2.5`.
    recorded = os.path.join(ROOT, "fuzz", "recorded")
    for name in sorted(os.listdir(recorded)):
        if name.endswith(".oni"):
            copy("fuzz_depth_oni", os.path.join(recorded, name))

    # --- ViSP dataset folders (fuzz_visp_sequence: "@@ NAME" starts a file, "#frame W H" makes a valid .bin) ---------
    poses = os.path.join(VISP, "mbt-depth", "Castle-simu", "CameraPose")
    pose_text = []
    for i in (1, 2):
        path = os.path.join(poses, "Camera_%03d.txt" % i)
        pose_text.append(open(path).read() if os.path.isfile(path) else "1 0 0 0\n0 1 0 0\n0 0 1 0.5\n0 0 0 1\n")
    out("fuzz_visp_sequence", "castle_simu_two_frames.txt",
        "@@ Depth/Depth_0001.bin\n#frame 640 480\n@@ Depth/Depth_0002.bin\n#frame 640 480\n"
        "@@ CameraPose/Camera_001.txt\n" + pose_text[0].rstrip("\n") + "\n@@ CameraPose/Camera_002.txt\n" +
        pose_text[1].rstrip("\n") + "\n@@ Models/chateau.cao\nV1\n")
    out("fuzz_visp_sequence", "castel_gap_and_small_frame.txt",
        "@@ castel/depth_image_0000.bin\n#frame 640 480\n@@ castel/depth_image_0002.bin\n#frame 4 3\n"
        "@@ castel/depth_image_1.bin\n#frame 640 480\n@@ castel/image_0000.pgm\nP5\n")
    out("fuzz_visp_sequence", "castle_simu_truncated_frame_nan_pose.txt",
        b"@@ Depth/Depth_0001.bin\n\x06\x00\x00\x00\x08\x00\x00\x00\x01\x02\n@@ CameraPose/Camera_001.txt\n"
        b"1 0 0 0\n0 1 0 0\n0 0 1 nan\n@@ Models/x\n\n")

    total = sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(CORPUS) for f in fs)
    print("seed corpora: %d files, %d bytes in %s" % (sum(len(fs) for _, _, fs in os.walk(CORPUS)), total, CORPUS))


if __name__ == "__main__":
    sys.exit(main())
