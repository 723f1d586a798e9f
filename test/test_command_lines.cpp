// The example programs' command lines, driven as a user drives them: the real programs (built beside this test, in
// the build's bin/) run as subprocesses, and each case checks the exit status and what the program says. Usage
// errors must exit 2 with "PROGRAM: message" and the hint to -h on stderr, before any work; the positive cases track
// a few frames of Castle-simu and check that intrinsics given as values or as a file are applied, not dropped.
//
// The documented commands of README.md and docs/*.md that take minutes are checked without running them: a stray
// argument appended to them makes the program stop at its final check, which it reaches only when every documented
// option and value before it parsed (values and lists are read, and refused, as each option is asked for).

#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>

#include "../examples/command_line.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

using pcl::cad_tracking::CameraIntrinsics;
using pcl::cad_tracking::CastleSimuDataset;
using pcl::cad_tracking::examples::CommandLine;
using pcl::cad_tracking::examples::ListShape;
using pcl::cad_tracking::examples::Quantity;
using pcl::cad_tracking::examples::UsageError;
using pcl::cad_tracking::test::ScratchDirectoryTest;

namespace {

const std::string castle_simu_root = std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth/Castle-simu";
const std::string castel_root = std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth/castel";

/** The folder of this test's executable, where the build puts the programs too (BUILD/bin). */
std::filesystem::path
binaryDirectory()
{
  return std::filesystem::read_symlink("/proc/self/exe").parent_path();
}

struct ProgramRun
{
  int status = -1; ///< exit status; -1 when the program did not exit normally
  std::string out; ///< its stdout
  std::string err; ///< its stderr
  double wall_s = 0.0;             ///< from its start to its end
  std::uint64_t peak_rss_bytes = 0; ///< its peak resident memory (wait4's ru_maxrss)
  bool killed_at_time_limit = false;
};

std::string
readFile(const std::filesystem::path& path)
{
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

/** Runs `program` from the build's bin/ with `arguments` (no shell), in `working_directory`, and collects what it
 * printed through files there. With a `time_limit_s`, a program still running after it is killed (a hang fails the
 * test instead of blocking it). */
ProgramRun
runProgram(const std::string& program, const std::vector<std::string>& arguments,
           const std::filesystem::path& working_directory, double time_limit_s = 0.0)
{
  const std::filesystem::path executable = binaryDirectory() / program;
  ProgramRun run;
  if (!std::filesystem::exists(executable)) {
    ADD_FAILURE() << executable << " is missing: build the programs (cmake --build BUILD) before this test";
    return run;
  }
  const std::filesystem::path out_path = working_directory / (program + ".stdout");
  const std::filesystem::path err_path = working_directory / (program + ".stderr");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> words = {executable.string()};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& word : words)
    argv.push_back(word.data());
  argv.push_back(nullptr);
  // The child starts in the working directory: the programs write their default outputs (out/...) relative to it.
  const std::filesystem::path previous = std::filesystem::current_path();
  std::filesystem::current_path(working_directory);
  pid_t pid = 0;
  const auto start = std::chrono::steady_clock::now();
  const int spawned = posix_spawn(&pid, executable.c_str(), &actions, nullptr, argv.data(), environ);
  std::filesystem::current_path(previous);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    ADD_FAILURE() << "posix_spawn " << executable << " failed: " << spawned;
    return run;
  }
  int wait_status = 0;
  rusage usage{};
  const auto seconds_since_start = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  while (wait4(pid, &wait_status, time_limit_s > 0.0 ? WNOHANG : 0, &usage) == 0) {
    if (seconds_since_start() > time_limit_s) {
      run.killed_at_time_limit = true;
      kill(pid, SIGKILL);
      wait4(pid, &wait_status, 0, &usage);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  run.wall_s = seconds_since_start();
  run.peak_rss_bytes = static_cast<std::uint64_t>(usage.ru_maxrss) * 1024; // Linux reports kilobytes
  run.status = WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : -1;
  run.out = readFile(out_path);
  run.err = readFile(err_path);
  return run;
}

bool
contains(const std::string& text, const std::string& part)
{
  return text.find(part) != std::string::npos;
}

/** The line of `text` that starts with `prefix`, or "" when none does. */
std::string
lineStartingWith(const std::string& text, const std::string& prefix)
{
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line))
    if (line.rfind(prefix, 0) == 0)
      return line;
  return "";
}

std::string
shortest(double value)
{
  char buffer[64];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

const std::vector<std::string> all_programs = {"pcl_cad_track",
                                               "pcl_cad_record_oni",
                                               "pcl_cad_render",
                                               "pcl_cad_simulate",
                                               "pcl_cad_simulation_realism",
                                               "pcl_cad_check_castle_simu",
                                               "pcl_cad_benchmark_basin",
                                               "pcl_cad_benchmark_init",
                                               "pcl_cad_benchmark_loss",
                                               "pcl_cad_benchmark_normals",
                                               "pcl_cad_benchmark_raw_normals",
                                               "pcl_cad_benchmark_readers",
                                               "pcl_cad_benchmark_renderer",
                                               "pcl_cad_benchmark_simulated",
                                               "pcl_cad_benchmark_tracking"};

class CommandLines : public ScratchDirectoryTest
{
protected:
  ProgramRun run(const std::string& program, const std::vector<std::string>& arguments)
  {
    return runProgram(program, arguments, dir_);
  }

  /** Expects a usage error: status 2, nothing on stdout, "PROGRAM: " and every part of `parts` on stderr's first
   * line, the hint to -h on the second. */
  void expectUsageError(const std::string& program, const std::vector<std::string>& arguments,
                        const std::vector<std::string>& parts)
  {
    std::string command = program;
    for (const std::string& argument : arguments)
      command += " " + argument;
    SCOPED_TRACE(command);
    const ProgramRun result = run(program, arguments);
    EXPECT_EQ(result.status, 2) << result.err;
    const std::string first_line = result.err.substr(0, result.err.find('\n'));
    EXPECT_EQ(first_line.rfind(program + ": ", 0), 0u) << result.err;
    for (const std::string& part : parts)
      EXPECT_TRUE(contains(first_line, part)) << "'" << part << "' not in: " << result.err;
    EXPECT_TRUE(contains(result.err, "run " + program + " -h for the options")) << result.err;
    EXPECT_TRUE(result.out.empty()) << result.out;
  }
};

// ---------------------------------------------------------------------------------------------------------------
// Every program

TEST_F(CommandLines, EveryProgramPrintsItsHelpAndExitsZero)
{
  for (const std::string& program : all_programs)
    for (const char* help : {"-h", "--help"}) {
      SCOPED_TRACE(program + " " + std::string(help));
      const ProgramRun result = run(program, {help});
      EXPECT_EQ(result.status, 0) << result.err;
      EXPECT_TRUE(contains(result.out + result.err, "Usage: ")) << result.out << result.err;
    }
}

TEST_F(CommandLines, EveryProgramRefusesAnUnknownOptionBeforeDoingAnything)
{
  for (const std::string& program : all_programs)
    expectUsageError(program, {"-no_such_option"}, {"unknown option -no_such_option"});
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out")) << "a program did work before refusing its command line";
}

TEST_F(CommandLines, EveryProgramRefusesAStrayArgument)
{
  for (const std::string& program : all_programs)
    expectUsageError(program, {"stray"}, {"unexpected argument 'stray'"});
}

// ---------------------------------------------------------------------------------------------------------------
// pcl_cad_track: refused command lines

TEST_F(CommandLines, TrackSuggestsTheNearestOptionForATypo)
{
  expectUsageError("pcl_cad_track", {"-sequense", "castel"}, {"unknown option -sequense", "did you mean -sequence?"});
  expectUsageError("pcl_cad_track", {"--sequence", "castel"}, {"did you mean -sequence?"});
  expectUsageError("pcl_cad_track", {"-sequence=castel"}, {"write -sequence castel"});
}

TEST_F(CommandLines, TrackRefusesNumbersThatDoNotReadCompletely)
{
  expectUsageError("pcl_cad_track", {"-frames", "abc"}, {"-frames", "'abc'", "whole number"});
  expectUsageError("pcl_cad_track", {"-frames", "2.5"}, {"-frames", "'2.5' is not a whole number"});
  expectUsageError("pcl_cad_track", {"-max_distance", "5cm"},
                   {"-max_distance: '5cm' is not a number", "metres", "e.g. 0.05"});
  expectUsageError("pcl_cad_track", {"-max_distance", "1e"}, {"-max_distance: '1e' is not a number"});
  expectUsageError("pcl_cad_track", {"-max_distance", ""}, {"-max_distance: '' is not a number"});
  expectUsageError("pcl_cad_track", {"-max_distance", "nan"}, {"-max_distance: 'nan' is not a finite number"});
  expectUsageError("pcl_cad_track", {"-max_distance", "inf"}, {"-max_distance: 'inf' is not a finite number"});
  expectUsageError("pcl_cad_track", {"-max_distance", "-inf"}, {"-max_distance: '-inf' is not a finite number"});
}

TEST_F(CommandLines, EveryKindOfNumberOptionRefusesNonFiniteValues)
{
  // One check in the parser (command_line.h) for every option of every program: values, list items, integers, and
  // the spellings that look like options ("-inf", "-NaN").
  for (const char* bad : {"nan", "NaN", "inf", "-inf", "Infinity", "-NaN"}) {
    const std::string quoted = "'" + std::string(bad) + "'";
    expectUsageError("pcl_cad_track", {"-max_distance", bad}, {"-max_distance: " + quoted + " is not a finite number"});
    expectUsageError("pcl_cad_track", {"-threads", bad}, {"-threads: " + quoted + " is not a finite number"});
    expectUsageError("pcl_cad_track", {"-fx", bad}, {"-fx: " + quoted + " is not a finite number"});
    expectUsageError("pcl_cad_render", {"-units_per_metre", bad},
                     {"-units_per_metre: " + quoted + " is not a finite number"});
    expectUsageError("pcl_cad_simulate", {"-frame_scale", bad},
                     {"-frame_scale: " + quoted + " is not a finite number"});
    expectUsageError("pcl_cad_benchmark_basin", {"-trials", bad}, {"-trials: " + quoted + " is not a finite number"});
    expectUsageError("pcl_cad_benchmark_simulated", {"-threads", bad},
                     {"-threads: " + quoted + " is not a finite number"});
  }
  expectUsageError("pcl_cad_track", {"-windows", "1,nan,2"}, {"-windows: 'nan' (item 2 of 1,nan,2) is not a finite"});
  expectUsageError("pcl_cad_simulate", {"-distortion", "0,0,inf,0,0"},
                   {"-distortion: 'inf' (item 3 of 0,0,inf,0,0) is not a finite"});
}

TEST_F(CommandLines, TrackRefusesAbsurdInitialPoses)
{
  // A 1e300 m translation used to track and then end the run in the summary ("summarize: value 0 is not finite",
  // exit 2 after half the summary): the error's norm() squared 1e300. Refused now before any work, naming the option.
  expectUsageError("pcl_cad_track", {"-initial_pose", "1,0,0,1e300,0,1,0,0,0,0,1,0,0,0,0,1", "-no_auto_init"},
                   {"-initial_pose: the translation (1e+300, 0, 0)", "more than 1e+06 m"});
  expectUsageError("pcl_cad_track", {"-initial_pose", "0,0,1e300,0,0,0"},
                   {"-initial_pose: the translation (0, 0, 1e+300)", "more than 1e+06 m"});
  expectUsageError("pcl_cad_track", {"-initial_pose", "0,0,2e6,0,0,0"}, {"-initial_pose: the translation", "2e+06 m"});
  // A 1e300 rad rotation vector made an all-NaN rotation, which the renderer refused mid-run.
  expectUsageError("pcl_cad_track", {"-initial_pose", "0,0,0.5,1e300,0,0"},
                   {"-initial_pose: the rotation vector (1e+300, 0, 0)", "more than 1000 rad"});
  expectUsageError("pcl_cad_track", {"-initial_pose", "0,0,0.5,nan,0,0"}, {"-initial_pose: 'nan' is not a finite"});
  expectUsageError("pcl_cad_track", {"-initial_pose", "1,0,0,0,0,1,0,0,0,0,1,inf,0,0,0,1"},
                   {"-initial_pose: 'inf' is not a finite"});
  expectUsageError("pcl_cad_track", {"-initial_pose", "1e300,0,0,0,0,1,0,0,0,0,1,0.5,0,0,0,1"},
                   {"-initial_pose: the rotation part is not a rotation"});
  expectUsageError("pcl_cad_track", {"-initial_pose", "2,0,0,0,0,2,0,0,0,0,2,0.5,0,0,0,1"},
                   {"-initial_pose: the rotation part is not a rotation"});
  expectUsageError("pcl_cad_track", {"-initial_pose", "-1,0,0,0,0,1,0,0,0,0,1,0.5,0,0,0,1"},
                   {"-initial_pose: the rotation part is not a rotation", "det = -1"});
  expectUsageError("pcl_cad_track", {"-initial_pose", "1,0,0,0,0,1,0,0,0,0,1,0.5,0,0,1,1"},
                   {"-initial_pose: the last row must be 0 0 0 1"});
  expectUsageError("pcl_cad_render",
                    {"-model", "m.ply", "-fx", "500", "-fy", "500", "-cx", "320", "-cy", "240", "-width", "640",
                     "-height", "480", "-pose", "0,0,1e300,0,0,0"},
                    {"-pose: the translation (0, 0, 1e+300)"});
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out")) << "a program did work before refusing its command line";
}

TEST_F(CommandLines, TrackRefusesValuesOutOfRange)
{
  expectUsageError("pcl_cad_track", {"-threads", "-3"}, {"-threads must be at least 1", "got -3"});
  expectUsageError("pcl_cad_track", {"-threads", "0"}, {"-threads must be at least 1"});
  expectUsageError("pcl_cad_track", {"-threads", "-2147483649"}, {"-threads: '-2147483649'", "too large"});
  expectUsageError("pcl_cad_track", {"-max_distance", "0"}, {"-max_distance must be more than 0"});
  expectUsageError("pcl_cad_track", {"-free_space", "1.5"}, {"-free_space must be between 0 and 1"});
  expectUsageError("pcl_cad_track", {"-frames", "0"}, {"-frames must be at least 1"});
  expectUsageError("pcl_cad_track", {"-windows", "10,2,40"}, {"-windows must be between 0 and 16", "item 3"});
}

TEST_F(CommandLines, TrackRefusesListsOfTheWrongLength)
{
  expectUsageError("pcl_cad_track", {"-iterations", "10,5"},
                   {"-iterations needs 3 counts, coarsest first (the 3 pyramid levels), got 2: 10,5"});
  expectUsageError("pcl_cad_track", {"-iterations", "10,5,4,2"}, {"-iterations needs 3 counts", "got 4"});
  expectUsageError("pcl_cad_track", {"-iterations", "10,,4"}, {"-iterations: '' (item 2 of 10,,4)"});
  expectUsageError("pcl_cad_track", {"-windows", "0,0"}, {"-windows needs 3 radii"});
}

TEST_F(CommandLines, TrackRefusesStrayDuplicatedAndValuelessArguments)
{
  expectUsageError("pcl_cad_track", {"castel"}, {"unexpected argument 'castel'"});
  expectUsageError("pcl_cad_track", {"-no_reset", "castel"},
                   {"unexpected argument 'castel' after -no_reset, which takes no value"});
  expectUsageError("pcl_cad_track", {"-iterations", "10", "5", "4"}, {"-iterations needs 3 counts", "got 1: 10"});
  expectUsageError("pcl_cad_track", {"-frames", "3", "5"},
                   {"unexpected argument '5'", "lists are separated by commas"});
  expectUsageError("pcl_cad_track", {"-frames", "3", "-frames", "4"}, {"-frames given 2 times (3 and 4)"});
  expectUsageError("pcl_cad_track", {"-no_reset", "-no_reset"}, {"-no_reset given 2 times"});
  expectUsageError("pcl_cad_track", {"-out"}, {"-out needs a value"});
  expectUsageError("pcl_cad_track", {"-frames", "-no_reset"}, {"-frames needs a value", "got the option -no_reset"});
  expectUsageError("pcl_cad_track", {"-renderer", "sofware"},
                   {"'sofware' is not one of vtk or software", "did you mean software?"});
}

TEST_F(CommandLines, TrackRefusesPartialOrDoubleIntrinsics)
{
  expectUsageError("pcl_cad_track", {"-fx", "700"}, {"-fx given without -fy, -cx and -cy"});
  expectUsageError("pcl_cad_track", {"-fx", "700", "-fy", "700", "-cx", "319.5"}, {"without -cy"});
  expectUsageError("pcl_cad_track",
                   {"-intrinsics", "camera.yaml", "-fx", "700", "-fy", "700", "-cx", "319.5", "-cy", "239.5"},
                   {"-intrinsics and -fx -fy -cx -cy exclude each other"});
  expectUsageError("pcl_cad_track", {"-fx", "-700", "-fy", "700", "-cx", "319.5", "-cy", "239.5"},
                   {"-fx must be more than 0"});
  // The size comes from the frames; pcl_cad_render is the program that takes one.
  expectUsageError("pcl_cad_track", {"-width", "640"}, {"unknown option -width"});
}

TEST_F(CommandLines, TrackRefusesOptionsTheChosenModeWouldDrop)
{
  expectUsageError("pcl_cad_track", {"-method", "frame_to_frame", "-free_space", "0.1"},
                   {"-free_space applies to -method model only"});
  expectUsageError("pcl_cad_track", {"-method", "frame_to_frame", "-relocalize_uncertain", "3"},
                   {"-relocalize_uncertain needs relocalization"});
  expectUsageError("pcl_cad_track", {"-no_relocalize", "-relocalize_uncertain", "3"},
                   {"-relocalize_uncertain needs relocalization, which -no_relocalize turns off"});
  expectUsageError("pcl_cad_track", {"-no_auto_init", "-relocalize_uncertain", "3"},
                   {"which -no_auto_init turns off (add -relocalize to keep it)"});
  expectUsageError("pcl_cad_track", {"-relocalize", "-no_relocalize"}, {"contradict each other"});
  expectUsageError("pcl_cad_track", {"-auto_init"}, {"-auto_init is the default"});
  expectUsageError("pcl_cad_track", {"-method", "frame_to_frame", "-relocalize"}, {"-relocalize needs -method model"});
}

TEST_F(CommandLines, TrackRefusesWhatTheSequenceCannotHonour)
{
  if (!std::filesystem::exists(castel_root) || !std::filesystem::exists(castle_simu_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  expectUsageError("pcl_cad_track", {"-sequence", "castel", "-corrected_gt"},
                   {"-corrected_gt needs ground truth, and castel has none"});
  expectUsageError("pcl_cad_track", {"-sequence", "castle-simu", "-frames", "41"},
                   {"-frames 41: castle-simu has 40 frames"});
  expectUsageError("pcl_cad_track", {"-device", "pcl_cad_tracking-camera://30/castle-simu", "-sequence", "castel"},
                   {"-device names the camera to track live; -sequence names another source"});
  expectUsageError("pcl_cad_track", {"-sequence", "castle-simu", "-undistort"},
                   {"-undistort: the intrinsics of castle-simu have no lens distortion to remove"});
  expectUsageError("pcl_cad_track",
                   {"-sequence", "castel", "-undistort", "-fx", "476", "-fy", "476", "-cx", "311", "-cy", "246"},
                   {"-undistort: the intrinsics of castel (-fx -fy -cx -cy) have no lens distortion"});
}

// ---------------------------------------------------------------------------------------------------------------
// pcl_cad_track with several objects: -object NAME=PART, -initial_pose NAME=NUMBERS

TEST_F(CommandLines, TrackRefusesMalformedObjectsAndNamedInitialPoses)
{
  const std::string cube = std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) + "/models/unit_cube.obj";
  const std::string pose = "0,0,1,0,0,0";
  expectUsageError("pcl_cad_track", {"-object", cube}, {"-object '" + cube + "': expected NAME=PART"});
  expectUsageError("pcl_cad_track", {"-object", "=" + cube}, {"-object '=" + cube + "': expected NAME=PART"});
  expectUsageError("pcl_cad_track", {"-object", "my mug=" + cube},
                   {"-object 'my mug=" + cube + "'", "the name 'my mug' may hold only letters, digits"});
  expectUsageError("pcl_cad_track", {"-object", "../up=" + cube}, {"the name '../up' may hold only"});
  expectUsageError("pcl_cad_track", {"-object", "mug="}, {"-object 'mug=': no model part after '='"});
  expectUsageError("pcl_cad_track", {"-object", "mug=" + cube + "@1,2,3"}, {"-object 'mug=" + cube + "@1,2,3': "});
  expectUsageError("pcl_cad_track", {"-object", "mug=" + cube, "-initial_pose", pose},
                   {"-initial_pose '" + pose + "': with -object, name the object: -initial_pose NAME=NUMBERS"});
  expectUsageError("pcl_cad_track", {"-object", "mug=" + cube, "-initial_pose", "cup=" + pose},
                   {"-initial_pose 'cup=" + pose + "': no -object is called 'cup' (the objects: mug)"});
  expectUsageError("pcl_cad_track",
                   {"-object", "mug=" + cube, "-initial_pose", "mug=" + pose, "-initial_pose", "mug=" + pose},
                   {"-initial_pose mug=... is given twice"});
  expectUsageError("pcl_cad_track", {"-object", "mug=" + cube, "-initial_pose", "mug=0,0,nan,0,0,0"},
                   {"-initial_pose mug"});
  expectUsageError("pcl_cad_track", {"-object", "mug=" + cube, "-initial_pose", "mug=0,0,1"},
                   {"-initial_pose mug"});
  expectUsageError("pcl_cad_track",
                   {"-object", "mug=" + cube, "-object", "box=" + cube, "-initial_pose", "mug=" + pose,
                    "-no_auto_init"},
                   {"-object box has no -initial_pose box=NUMBERS, and -no_auto_init turns its search off"});
  expectUsageError("pcl_cad_track", {"-object", "mug=" + cube, "-initial_pose", "mug=" + pose, "-model", cube},
                   {"-model and -object"});
  expectUsageError("pcl_cad_track",
                   {"-object", "mug=" + cube, "-initial_pose", "mug=" + pose, "-method", "frame_to_frame"},
                   {"-object needs -method model"});
  for (const std::vector<std::string>& alone :
       std::vector<std::vector<std::string>>{{"-corrected_gt"}, {"-paper_histograms"}}) {
    std::vector<std::string> arguments = {"-object", "mug=" + cube, "-initial_pose", "mug=" + pose};
    arguments.insert(arguments.end(), alone.begin(), alone.end());
    expectUsageError("pcl_cad_track", arguments, {alone.front() + " is not available with -object"});
  }
  // Without -object, -initial_pose stays one unnamed pose, given once.
  expectUsageError("pcl_cad_track", {"-initial_pose", pose, "-initial_pose", pose}, {"-initial_pose"});
  // -support_plane: auto, off or four numbers with a normal; with the model-based tracker, without what several
  // objects lack.
  expectUsageError("pcl_cad_track", {"-support_plane", "table"},
                   {"-support_plane: 'table' is not a finite number (or auto, or off)"});
  expectUsageError("pcl_cad_track", {"-support_plane", "0,0,0,1"},
                   {"-support_plane: a plane's normal (A,B,C) must not be zero"});
  expectUsageError("pcl_cad_track", {"-support_plane", "0,0,1"}, {"-support_plane: expected 4 numbers A,B,C,D"});
  expectUsageError("pcl_cad_track", {"-support_plane", "auto", "-method", "frame_to_frame"},
                   {"-support_plane needs -method model"});
  expectUsageError("pcl_cad_track", {"-support_plane", "auto", "-renderer", "software", "-corrected_gt"},
                   {"-corrected_gt is not available with -object (several objects) or -support_plane yet"});
  if (std::filesystem::exists(castle_simu_root)) {
    // One model with a support plane: tracked by the several-object tracker as one object named after its file,
    // started by the search, as accurate as alone; Castle-simu shows no table, and the castle's own faces, each of
    // which cuts into it, are refused as its support.
    const ProgramRun one = run("pcl_cad_track", {"-sequence", "castle-simu", "-renderer", "software", "-support_plane",
                                                 "auto", "-frames", "16", "-out", path("one_plane")});
    ASSERT_EQ(one.status, 0) << one.err;
    EXPECT_TRUE(contains(one.out, "1 objects tracked together")) << one.out;
    EXPECT_TRUE(contains(one.out, "start: found on frame 0 by the search")) << one.out;
    EXPECT_TRUE(contains(one.out, "support plane: never found (no support plane yet: the plane 1 found would cut into "
                                  "\"chateau\"")) << one.out;
    const std::string translation = lineStartingWith(one.out, "  translation error mean ");
    ASSERT_FALSE(translation.empty()) << one.out;
    EXPECT_LT(std::stod(translation.substr(25)), 0.1) << translation;
    EXPECT_TRUE(std::filesystem::exists(path("one_plane") + "/trajectory_chateau_tum.txt"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out")) << "a refused command line did work";
}

TEST_F(CommandLines, TrackFollowsSeveralObjectsAndWritesEachOnesTrajectory)
{
  if (!std::filesystem::exists(castle_simu_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  // Castle-simu's model as two -object parts of one object "castle" (its own parts: the castle and the cube on it),
  // and a second object that never comes into view (5 m to the side). The castle must be tracked as the one-object
  // run tracks it, and the other object must be lost on every frame and never given a pose in its trajectory.
  const CastleSimuDataset dataset(castle_simu_root);
  const std::vector<pcl::cad_tracking::CadModelPart> parts = dataset.modelParts();
  ASSERT_EQ(parts.size(), 2u);
  std::string cube_part = parts[1].path + "@";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      cube_part += (r + c > 0 ? "," : "") + shortest(parts[1].model_from_part.matrix()(r, c));
  const Eigen::Matrix4d start = dataset.depthCameraFromModel(0).matrix();
  std::string start_text;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      start_text += (r + c > 0 ? "," : "") + shortest(start(r, c));
  const std::string cube = std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) + "/models/unit_cube.obj";

  const ProgramRun alone = run("pcl_cad_track", {"-sequence", "castle-simu", "-renderer", "software", "-no_auto_init",
                                                 "-out", path("alone")});
  ASSERT_EQ(alone.status, 0) << alone.err;
  const ProgramRun together =
      run("pcl_cad_track", {"-sequence", "castle-simu", "-renderer", "software", "-object", "castle=" + parts[0].path,
                            "-object", "castle=" + cube_part, "-initial_pose", "castle=" + start_text, "-object",
                            "far_box=" + cube, "-initial_pose", "far_box=5,0,1,0,0,0", "-no_relocalize", "-out",
                            path("together")});
  ASSERT_EQ(together.status, 0) << together.err;
  // -view with several objects: the window (on the library's Xvfb here) and its screenshots, each object named with
  // its colour.
  const ProgramRun viewed =
      run("pcl_cad_track", {"-sequence", "castle-simu", "-renderer", "software", "-object", "castle=" + parts[0].path,
                            "-object", "castle=" + cube_part, "-initial_pose", "castle=" + start_text, "-object",
                            "far_box=" + cube, "-initial_pose", "far_box=5,0,1,0,0,0", "-frames", "2", "-view",
                            "-view_screenshots", path("viewed"), "-out", path("viewed_out")});
  ASSERT_EQ(viewed.status, 0) << viewed.err;
  EXPECT_TRUE(contains(viewed.out, "wrote 2 view_NNNNN.png to " + path("viewed") +
                                       " (objects: castle white, far_box red)"))
      << viewed.out;
  for (const char* name : {"/view_00000.png", "/view_00001.png"})
    EXPECT_GT(std::filesystem::file_size(path("viewed") + name), 10000u) << name;
  EXPECT_TRUE(contains(together.out, "object castle (20 triangles, 2 part(s))")) << together.out;
  EXPECT_TRUE(contains(together.out, "states: tracking 40, uncertain 0, lost 0")) << together.out;
  EXPECT_TRUE(contains(together.out, "states: tracking 0, uncertain 0, lost 40")) << together.out;
  EXPECT_TRUE(contains(together.out, "trajectory_far_box_tum.txt: 0 poses")) << together.out;

  const auto poses = [](const std::string& file) {
    std::vector<std::vector<double>> rows;
    std::istringstream lines(readFile(file));
    std::string line;
    while (std::getline(lines, line)) {
      if (line.empty() || line[0] == '#')
        continue;
      std::istringstream fields(line);
      std::vector<double> row(8);
      for (double& value : row)
        fields >> value;
      rows.push_back(row);
    }
    return rows;
  };
  const auto reference = poses(path("alone") + "/trajectory_tum.txt");
  const auto castle = poses(path("together") + "/trajectory_castle_tum.txt");
  ASSERT_EQ(reference.size(), 40u);
  ASSERT_EQ(castle.size(), reference.size());
  double largest_difference_m = 0.0;
  for (std::size_t i = 0; i < castle.size(); ++i) {
    EXPECT_EQ(castle[i][0], reference[i][0]) << "frame " << i << "'s timestamp";
    for (int j = 1; j < 4; ++j)
      largest_difference_m = std::max(largest_difference_m, std::abs(castle[i][j] - reference[i][j]));
  }
  // The far object owns no pixel, so the castle's frame is the one-object frame (up to the order of float sums).
  EXPECT_LT(largest_difference_m, 1e-5);
  EXPECT_TRUE(poses(path("together") + "/trajectory_far_box_tum.txt").empty());

  std::istringstream csv(readFile(path("together") + "/frames.csv"));
  std::string header, line;
  std::getline(csv, header);
  EXPECT_TRUE(contains(header, "castle_state,castle_model_inlier_ratio")) << header;
  EXPECT_TRUE(contains(header, "far_box_state")) << header;
  int rows = 0, far_lost = 0;
  while (std::getline(csv, line)) {
    ++rows;
    far_lost += contains(line, ",lost,") ? 1 : 0;
  }
  EXPECT_EQ(rows, 40);
  EXPECT_EQ(far_lost, 40);
}

TEST_F(CommandLines, TrackReadsTheObjectsOfASceneFolderAndScoresEachAgainstItsGroundTruth)
{
  if (!std::filesystem::exists(castle_simu_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  // Castle-simu rewritten in the TUM layout with a world frame of its own (world_from_model W, so that the objects'
  // poses must be composed, not taken as the camera's) and objects.txt naming two objects: the castle (its whole
  // model, at W) and a box 5 m to its side that is never in view. `-sequence FOLDER` alone must track both together,
  // from frame 0's ground truth, and score each against camera_from_world * world_from_object.
  const CastleSimuDataset dataset(castle_simu_root);
  const std::string folder = path("castle_scene");
  std::filesystem::create_directories(folder + "/depth");
  Eigen::Isometry3d world_from_model = Eigen::Isometry3d::Identity();
  world_from_model.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, 1.0, -0.2).normalized()).toRotationMatrix();
  world_from_model.translation() = Eigen::Vector3d(0.4, -1.2, 0.75);
  std::ofstream depth_list(folder + "/depth.txt"), ground_truth(folder + "/groundtruth.txt");
  depth_list.precision(17);
  ground_truth.precision(17);
  for (int i = 0; i < dataset.numFrames(); ++i) {
    const std::string name = "depth/" + std::to_string(i) + ".png";
    pcl::cad_tracking::saveDepthPng(folder + "/" + name, dataset.loadDepth(i), 5000.0);
    const double timestamp_s = i / 30.0;
    depth_list << timestamp_s << ' ' << name << '\n';
    const Eigen::Isometry3d world_from_camera = world_from_model * dataset.depthCameraFromModel(i).inverse();
    const Eigen::Quaterniond q(world_from_camera.linear());
    ground_truth << timestamp_s << ' ' << world_from_camera.translation().x() << ' '
                 << world_from_camera.translation().y() << ' ' << world_from_camera.translation().z() << ' ' << q.x()
                 << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  depth_list.close();
  ground_truth.close();
  pcl::cad_tracking::saveRosCameraInfoYaml(folder + "/depth_camera.yaml", dataset.depthIntrinsics(), "castle");
  pcl::cad_tracking::saveMeshPly(folder + "/castle.ply", pcl::cad_tracking::loadCadModel(dataset.modelParts()));
  const auto matrixText = [](const Eigen::Isometry3d& transform) {
    std::string text;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        text += " " + shortest(transform.matrix()(r, c));
    return text;
  };
  const Eigen::Isometry3d world_from_box = world_from_model * Eigen::Translation3d(5.0, 0.0, 1.0);
  std::ofstream(folder + "/objects.txt") << "# the castle and a box out of view\n"
                                         << "castle castle.ply" << matrixText(world_from_model) << '\n'
                                         << "far_box " << PCL_CAD_TRACKING_TEST_DATA_DIR "/models/unit_cube.ply"
                                         << matrixText(world_from_box) << " symmetric\n";

  const ProgramRun result =
      run("pcl_cad_track", {"-sequence", folder, "-renderer", "software", "-out", path("scene_out")});
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_TRUE(contains(result.out, "2 objects tracked together (MultiObjectTracker, from objects.txt)")) << result.out;
  EXPECT_TRUE(contains(result.out, "object castle (20 triangles, 1 part(s)):")) << result.out;
  EXPECT_TRUE(contains(result.out, "object far_box (12 triangles, 1 part(s), symmetric):")) << result.out;
  EXPECT_TRUE(contains(result.out, "states: tracking 40, uncertain 0, lost 0")) << result.out;
  EXPECT_TRUE(contains(result.out, "states: tracking 0, uncertain 0, lost 40")) << result.out;
  // The castle's errors, read from its summary line: as the one-object tracker's on Castle-simu (0.03 mm mean),
  // with the PNG's 0.2 mm depth steps on top.
  const std::string castle_errors =
      lineStartingWith(result.out, "  against ground truth on its 40 tracked frames: ADD-S mean ");
  ASSERT_FALSE(castle_errors.empty()) << result.out;
  const double adds_mean_mm = std::stod(castle_errors.substr(castle_errors.find("ADD-S mean ") + 11));
  EXPECT_GT(adds_mean_mm, 0.0);
  EXPECT_LT(adds_mean_mm, 0.5) << castle_errors;
  const std::string translation = lineStartingWith(result.out, "  translation error mean ");
  ASSERT_FALSE(translation.empty()) << result.out;
  EXPECT_LT(std::stod(translation.substr(translation.find("max ") + 4)), 1.0) << translation;
  EXPECT_TRUE(contains(result.out, "reported tracking while beyond 10 mm / 5 deg of the truth: 0 frame(s)"))
      << result.out;
  EXPECT_TRUE(contains(result.out, "beyond 10 mm / 5 deg of the truth (ADD-S, symmetric): 0 frame(s)")) << result.out;
  // A lost object is held in the scene, not searched for again, unless -relocalize asks.
  EXPECT_FALSE(contains(result.out, "searches (GlobalPoseSearch)")) << result.out;

  // Each object's ground truth file is the frame's camera_from_world composed with the object's pose.
  std::istringstream truth_lines(readFile(path("scene_out") + "/ground_truth_castle_tum.txt"));
  std::string line;
  std::getline(truth_lines, line); // header
  ASSERT_TRUE(static_cast<bool>(std::getline(truth_lines, line)));
  std::istringstream first(line);
  double timestamp_s = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
  first >> timestamp_s >> tx >> ty >> tz;
  const Eigen::Vector3d expected = dataset.depthCameraFromModel(0).inverse().translation(); // castle_from_camera
  EXPECT_NEAR((Eigen::Vector3d(tx, ty, tz) - expected).norm(), 0.0, 1e-6);
  EXPECT_TRUE(std::filesystem::exists(path("scene_out") + "/ground_truth_far_box_tum.txt"));

  // Without -initial_pose, each object is searched for on the pixels the others do not explain: the castle is found
  // on the first frame and then tracked as from the ground truth; the box, never in view, is never given a pose
  // (searched every ObjectSearchTriggers::backoff_frames frames).
  // Named as in objects.txt, both are still scored against its ground truth.
  const ProgramRun searched =
      run("pcl_cad_track", {"-sequence", folder, "-renderer", "software", "-object", "castle=" + folder + "/castle.ply",
                            "-object", "far_box=" + std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) +
                                           "/models/unit_cube.ply",
                            "-frames", "12", "-relocalize", "-out", path("searched"), "-overlay",
                            path("searched_overlay")});
  ASSERT_EQ(searched.status, 0) << searched.err;
  // -overlay: every frame's images, each object outlined in its own colour.
  EXPECT_TRUE(contains(searched.out, "wrote 12 overlay_NNNNN.png and residual_NNNNN.png pairs to " +
                                         path("searched_overlay") + " (object outlines: castle white, far_box red)"))
      << searched.out;
  EXPECT_TRUE(std::filesystem::exists(path("searched_overlay") + "/overlay_00011.png"));
  EXPECT_TRUE(contains(searched.out, "start: found on frame 0 by the search")) << searched.out;
  EXPECT_TRUE(contains(searched.out, "start: never found by the search")) << searched.out;
  EXPECT_TRUE(contains(searched.out, "trajectory_far_box_tum.txt: 0 poses")) << searched.out;
  // Found on frame 0, it is tracked from frame 1 on: 11 of the 12 frames.
  const std::string searched_errors =
      lineStartingWith(searched.out, "  against ground truth on its 11 tracked frames: ADD-S mean ");
  ASSERT_FALSE(searched_errors.empty()) << searched.out;
  EXPECT_LT(std::stod(searched_errors.substr(searched_errors.find("ADD-S mean ") + 11)), 0.5) << searched_errors;
  EXPECT_TRUE(contains(searched.out, "reported tracking while beyond 10 mm / 5 deg of the truth: 0 frame(s)"))
      << searched.out;
  // searches.csv: every search, the castle's one that found it scored against the truth, the box's (frames 0, 5,
  // 10: the backoff) with the reason nothing was found.
  EXPECT_TRUE(contains(searched.out, "searches.csv (4 searches)")) << searched.out;
  std::istringstream searches(readFile(path("searched") + "/searches.csv"));
  std::string header, search_line;
  std::getline(searches, header);
  EXPECT_EQ(header, "frame,object,found,search_ms,adds_mm_of_found,failure");
  std::vector<std::string> box_frames;
  while (std::getline(searches, search_line)) {
    std::vector<std::string> fields;
    std::istringstream cells(search_line);
    for (std::string cell; std::getline(cells, cell, ',');)
      fields.push_back(cell);
    if (!search_line.empty() && search_line.back() == ',')
      fields.emplace_back(); // an empty last field: getline gives none
    ASSERT_EQ(fields.size(), 6u) << search_line;
    if (fields[1] == "castle") {
      EXPECT_EQ(fields[0], "0");
      EXPECT_EQ(fields[2], "1");
      EXPECT_LT(std::stod(fields[4]), 0.5) << search_line;
    } else {
      EXPECT_EQ(fields[1], "far_box");
      EXPECT_EQ(fields[2], "0");
      EXPECT_FALSE(fields[5].empty()) << search_line;
      box_frames.push_back(fields[0]);
    }
  }
  EXPECT_EQ(box_frames, (std::vector<std::string>{"0", "5", "10"}));

  // A model given on the command line still tracks one object, the folder's objects.txt notwithstanding (placed in
  // the ground truth's world, as a one-object model is).
  std::string placed = folder + "/castle.ply@";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      placed += (r + c > 0 ? "," : "") + shortest(world_from_model.matrix()(r, c));
  const ProgramRun one = run("pcl_cad_track", {"-sequence", folder, "-model", placed, "-renderer", "software",
                                               "-no_auto_init", "-frames", "3", "-out", path("one")});
  EXPECT_EQ(one.status, 0) << one.err;
  EXPECT_TRUE(contains(one.out, "frames tracked: 3 of 3")) << one.out;
  expectUsageError("pcl_cad_track", {"-sequence", folder, "-initial_pose", "0,0,1,0,0,0"},
                   {"-initial_pose: castle_scene names 2 objects (objects.txt)"});
}

// ---------------------------------------------------------------------------------------------------------------
// pcl_cad_track: intrinsics given on the command line are applied, to the ViSP datasets too

class TrackIntrinsics : public CommandLines
{
protected:
  void SetUp() override
  {
    CommandLines::SetUp();
    if (!std::filesystem::exists(castle_simu_root))
      GTEST_SKIP() << "visp-images-data is not installed";
    intrinsics_ = CastleSimuDataset(castle_simu_root).depthIntrinsics();
  }

  /** Tracks the first 3 frames of Castle-simu from its known pose; returns the "final camera_from_model" line. */
  std::string trackThreeFrames(const std::vector<std::string>& extra, const std::string& out)
  {
    std::vector<std::string> arguments = {"-sequence", "castle-simu", "-frames", "3", "-no_auto_init", "-out", out};
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    const ProgramRun result = run("pcl_cad_track", arguments);
    EXPECT_EQ(result.status, 0) << result.err;
    EXPECT_TRUE(contains(result.out, "frames tracked: 3 of 3")) << result.out;
    const std::string final_line = lineStartingWith(result.out, "final camera_from_model: translation (");
    EXPECT_FALSE(final_line.empty()) << result.out;
    return final_line;
  }

  std::vector<std::string> valueArguments(const CameraIntrinsics& k) const
  {
    return {"-fx", shortest(k.fx), "-fy", shortest(k.fy), "-cx", shortest(k.cx), "-cy", shortest(k.cy)};
  }

  CameraIntrinsics intrinsics_;
};

TEST_F(TrackIntrinsics, ValuesEqualToTheDatasetsGiveTheSamePose)
{
  const std::string reference = trackThreeFrames({}, path("plain"));
  EXPECT_EQ(trackThreeFrames(valueArguments(intrinsics_), path("values")), reference);
}

TEST_F(TrackIntrinsics, ARosYamlForTheDatasetGivesTheSamePose)
{
  const std::string yaml = path("castle_simu_depth.yaml");
  pcl::cad_tracking::saveRosCameraInfoYaml(yaml, intrinsics_, "castle_simu_depth");
  const std::string reference = trackThreeFrames({}, path("plain"));
  EXPECT_EQ(trackThreeFrames({"-intrinsics", yaml}, path("yaml")), reference);
}

TEST_F(TrackIntrinsics, OtherValuesAreAppliedNotDropped)
{
  CameraIntrinsics other = intrinsics_;
  other.fx = other.fy = 650.0;
  const std::string reference = trackThreeFrames({}, path("plain"));
  const std::string changed = trackThreeFrames(valueArguments(other), path("other"));
  EXPECT_NE(changed, reference) << "-fx 650 was ignored";
}

TEST_F(TrackIntrinsics, AFileOfAnotherImageSizeIsRefused)
{
  CameraIntrinsics half = intrinsics_;
  half.width /= 2;
  half.height /= 2;
  half.cx /= 2;
  half.cy /= 2;
  const std::string yaml = path("half.yaml");
  pcl::cad_tracking::saveRosCameraInfoYaml(yaml, half);
  const ProgramRun result =
      run("pcl_cad_track", {"-sequence", "castle-simu", "-frames", "3", "-intrinsics", yaml, "-out", path("o")});
  EXPECT_EQ(result.status, 2);
  EXPECT_TRUE(contains(result.err, "320 x 240")) << result.err;
  EXPECT_TRUE(contains(result.err, "the frames of castle-simu are 640 x 480")) << result.err;
}

TEST_F(TrackIntrinsics, ValuesApplyToATumFolderAsItsOwnFileDoes)
{
  // A tiny simulated sequence in the TUM layout with its depth_camera.yaml; the library's reader takes the values.
  const ProgramRun simulated = run("pcl_cad_simulate", {"-sequence", "seq1.1", "-sensor", "ideal", "-frame_scale",
                                                        "0.02", "-out", path("simulated")});
  ASSERT_EQ(simulated.status, 0) << simulated.err;
  const std::string folder = path("simulated/seq1.1_ideal");
  const CameraIntrinsics own = pcl::cad_tracking::loadCameraIntrinsics(folder + "/depth_camera.yaml");
  const std::vector<std::string> common = {"-sequence",     folder,      "-frames", "2",
                                           "-no_auto_init", "-renderer", "software"};
  std::vector<std::string> plain = common, values = common;
  plain.insert(plain.end(), {"-out", path("plain")});
  values.insert(values.end(), {"-out", path("values")});
  const std::vector<std::string> k = valueArguments(own);
  values.insert(values.end(), k.begin(), k.end());
  const ProgramRun a = run("pcl_cad_track", plain);
  const ProgramRun b = run("pcl_cad_track", values);
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  const std::string final_a = lineStartingWith(a.out, "final camera_from_model:");
  EXPECT_FALSE(final_a.empty()) << a.out;
  EXPECT_EQ(lineStartingWith(b.out, "final camera_from_model:"), final_a);
}

// ---------------------------------------------------------------------------------------------------------------
// Special files in the place of an input (issue 30): a FIFO groundtruth.txt or -pose_file blocked the programs in
// open() for ever, a link to /dev/zero or a 3 GiB sparse file was read until about 1.1 GB were allocated. Each run
// here is killed after 20 s (a regression fails, not hangs); a refusal must come within a second of the program's
// own start-up (its -h run, measured here) and without 50 MB of memory beyond that run's.

class SpecialInputFiles : public CommandLines
{
protected:
  /** A TUM folder with one readable 8 x 6 frame and no ground truth. */
  std::string tumFolder(const std::string& name) const
  {
    std::filesystem::create_directories(path(name + "/depth"));
    pcl::cad_tracking::DepthFrame frame(8, 6);
    std::fill(frame.depth_m.begin(), frame.depth_m.end(), 1.0f);
    pcl::cad_tracking::saveDepthPng(path(name + "/depth/0.png"), frame, 5000.0);
    std::ofstream(path(name + "/depth.txt")) << "1305031102.175304 depth/0.png\n";
    return path(name);
  }

  /** A FIFO, a link to /dev/zero and a 3 GiB sparse file at `name`, one after the other, each handed to `check`. */
  void forEachSpecialFile(const std::string& name,
                          const std::function<void(const std::string& file, const std::string& phrase)>& check) const
  {
    const std::string file = path(name);
    const std::vector<std::pair<std::function<void()>, std::string>> kinds = {
        {[&] { ASSERT_EQ(::mkfifo(file.c_str(), 0600), 0); }, "is a FIFO, not a regular file"},
        {[&] { std::filesystem::create_symlink("/dev/zero", file); },
         "is a character device (a symbolic link to /dev/zero), not a regular file"},
        {[&] {
           std::ofstream(file, std::ios::binary).put('#');
           std::filesystem::resize_file(file, std::uint64_t{3} << 30);
         },
         "the file has 3221225472 bytes, more than the"}};
    for (const auto& [make, phrase] : kinds) {
      std::filesystem::remove(file);
      make();
      check(file, phrase);
    }
    std::filesystem::remove(file);
  }

  /** Runs `program` on a special file and expects exit status 2 with `phrase` and the file's path on stderr, within
   * a second of `baseline`'s time and within 50 MB of its memory. */
  void expectRefusedQuickly(const std::string& program, const std::vector<std::string>& arguments,
                            const std::string& file, const std::string& phrase, const ProgramRun& baseline)
  {
    SCOPED_TRACE(program + " on " + file);
    const ProgramRun result = runProgram(program, arguments, dir_, 20.0);
    EXPECT_FALSE(result.killed_at_time_limit) << "still running after 20 s";
    EXPECT_EQ(result.status, 2) << result.err;
    EXPECT_TRUE(contains(result.err, file + ": " + phrase)) << result.err;
    EXPECT_LT(result.wall_s, baseline.wall_s + 1.0);
    EXPECT_LT(result.peak_rss_bytes, baseline.peak_rss_bytes + (std::uint64_t{50} << 20));
    std::printf("%s on %s: %.3f s, peak RSS %.1f MB (%s -h: %.3f s, %.1f MB)\n", program.c_str(),
                std::filesystem::path(file).filename().string().c_str(), result.wall_s,
                static_cast<double>(result.peak_rss_bytes) / 1e6, program.c_str(), baseline.wall_s,
                static_cast<double>(baseline.peak_rss_bytes) / 1e6);
  }

  const std::string unit_cube = PCL_CAD_TRACKING_TEST_DATA_DIR "/models/unit_cube.ply";
  const std::vector<std::string> intrinsics = {"-fx", "6", "-fy", "6", "-cx", "3.5", "-cy", "2.5"};
};

TEST_F(SpecialInputFiles, TrackRefusesThemAsGroundTruthAndDepthList)
{
  const ProgramRun baseline = runProgram("pcl_cad_track", {"-h"}, dir_, 20.0);
  ASSERT_EQ(baseline.status, 0) << baseline.err;
  const std::string folder = tumFolder("tum");
  std::vector<std::string> arguments = {"-sequence", folder,     "-model", unit_cube, "-no_auto_init",
                                        "-renderer", "software", "-out",   path("out")};
  arguments.insert(arguments.end(), intrinsics.begin(), intrinsics.end());
  forEachSpecialFile("tum/groundtruth.txt", [&](const std::string& file, const std::string& phrase) {
    expectRefusedQuickly("pcl_cad_track", arguments, file, phrase, baseline);
  });
  std::filesystem::rename(path("tum/depth.txt"), path("depth.txt.kept"));
  forEachSpecialFile("tum/depth.txt", [&](const std::string& file, const std::string& phrase) {
    expectRefusedQuickly("pcl_cad_track", arguments, file, phrase, baseline);
  });
}

TEST_F(SpecialInputFiles, RenderRefusesThemAsPoseFile)
{
  const ProgramRun baseline = runProgram("pcl_cad_render", {"-h"}, dir_, 20.0);
  ASSERT_EQ(baseline.status, 0) << baseline.err;
  std::vector<std::string> arguments = {"-model",  unit_cube, "-width",    "8",        "-height",
                                        "6",       "-pose_file", path("pose.txt"), "-renderer", "software",
                                        "-out",    path("render")};
  arguments.insert(arguments.end(), intrinsics.begin(), intrinsics.end());
  forEachSpecialFile("pose.txt", [&](const std::string& file, const std::string& phrase) {
    expectRefusedQuickly("pcl_cad_render", arguments, file, phrase, baseline);
  });
}

TEST_F(SpecialInputFiles, TrackNamesTheModelFileThatTheSearchOrTheReaderRefuses)
{
  const std::string folder = tumFolder("tum");
  // A model 10 um across: GlobalPoseSearch refuses its extent, which it cannot tie to a file; the program does.
  const std::string tiny = write("tiny.obj", "v 0 0 0\nv 0.00001 0 0\nv 0 0.00001 0\nf 1 2 3\n");
  std::vector<std::string> arguments = {"-sequence", folder, "-model", tiny, "-renderer", "software",
                                        "-out",      path("out")};
  arguments.insert(arguments.end(), intrinsics.begin(), intrinsics.end());
  const ProgramRun degenerate = runProgram("pcl_cad_track", arguments, dir_, 60.0);
  EXPECT_EQ(degenerate.status, 2) << degenerate.err;
  EXPECT_TRUE(contains(degenerate.err, tiny + ": this model cannot serve the global pose search")) << degenerate.err;
  EXPECT_TRUE(contains(degenerate.err, "the model's extent is degenerate")) << degenerate.err;
  // A legacy VTK header ending without a line end: std::out_of_range's "basic_string::substr" was all it said.
  const std::string title_only = write("title_only.vtk", "# vtk DataFile Version 3.0\nx");
  arguments[3] = title_only;
  const ProgramRun header = runProgram("pcl_cad_track", arguments, dir_, 60.0);
  EXPECT_EQ(header.status, 2) << header.err;
  EXPECT_TRUE(contains(header.err, title_only + ":2: the file ends after line 2")) << header.err;
  EXPECT_FALSE(contains(header.err, "substr")) << header.err;
}

// ---------------------------------------------------------------------------------------------------------------
// The other programs

TEST_F(CommandLines, RenderRefusesWhatItWouldHaveMisread)
{
  const std::vector<std::string> values = {"-fx", "525", "-fy", "525", "-cx", "319.5", "-cy", "239.5"};
  expectUsageError("pcl_cad_render", {"-modle", "m.ply"}, {"unknown option -modle", "did you mean -model?"});
  expectUsageError("pcl_cad_render", {"-model", "m.ply", "-fx", "525"}, {"-fx given without -fy, -cx and -cy"});
  std::vector<std::string> no_size = {"-model", "m.ply", "-pose", "0,0,1,0,0,0"};
  no_size.insert(no_size.end(), values.begin(), values.end());
  expectUsageError("pcl_cad_render", no_size, {"need -width and -height"});
  std::vector<std::string> both = no_size;
  both.insert(both.end(), {"-width", "640", "-height", "480", "-intrinsics", "k.yaml"});
  expectUsageError("pcl_cad_render", both, {"exclude each other"});
  std::vector<std::string> sized = no_size;
  sized.insert(sized.end(), {"-width", "640x480", "-height", "480"});
  expectUsageError("pcl_cad_render", sized, {"-width: '640x480' is not a number"});
  std::vector<std::string> two_poses = no_size;
  two_poses.insert(two_poses.end(), {"-width", "640", "-height", "480", "-pose_file", "p.txt"});
  expectUsageError("pcl_cad_render", two_poses, {"-pose and -pose_file exclude each other"});
  expectUsageError("pcl_cad_render", {"-model", "m.ply", "-width", "640"}, {"-width given without -height"});
  expectUsageError("pcl_cad_render", {"-model", "m.ply", "-units_per_metre", "1000mm"},
                   {"-units_per_metre: '1000mm' is not a number"});
  expectUsageError("pcl_cad_render", {"-model"}, {"-model needs a value"});
}

TEST_F(CommandLines, RenderTakesIntrinsicsAsValues)
{
  if (!std::filesystem::exists(castle_simu_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  const ProgramRun result = run("pcl_cad_render", {"-model",     castle_simu_root + "/Models/chateau.cao",
                                                   "-fx",        "70",
                                                   "-fy",        "70",
                                                   "-cx",        "31.5",
                                                   "-cy",        "23.5",
                                                   "-width",     "64",
                                                   "-height",    "48",
                                                   "-pose_file", castle_simu_root + "/CameraPose/Camera_001.txt",
                                                   "-renderer",  "software",
                                                   "-out",       path("castle")});
  EXPECT_EQ(result.status, 0) << result.err;
  EXPECT_TRUE(contains(result.out, "at 64 x 48")) << result.out;
  EXPECT_TRUE(std::filesystem::exists(path("castle_depth.png")));
}

TEST_F(CommandLines, SimulateChecksNamesAndLists)
{
  expectUsageError("pcl_cad_simulate", {"-senser", "ideal"}, {"did you mean -sensor?"});
  expectUsageError("pcl_cad_simulate", {"-sequence", "seq1.l"}, {"'seq1.l' is not one of", "did you mean seq1.1?"});
  expectUsageError("pcl_cad_simulate", {"-sensor", "kinect_v2"},
                   {"'kinect_v2' is not one of", "did you mean kinect_v1?"});
  expectUsageError("pcl_cad_simulate", {"-sequence", "seq1.1,,bunny"}, {"has an empty name"});
  expectUsageError("pcl_cad_simulate", {"-distortion", "0.1,0.2"},
                   {"-distortion needs 5 numbers, k1,k2,p1,p2,k3, got 2: 0.1,0.2"});
  expectUsageError("pcl_cad_simulate", {"-frame_scale", "0"}, {"-frame_scale must be more than 0"});
  expectUsageError("pcl_cad_simulate", {"-frame_scale", "half"}, {"-frame_scale: 'half' is not a number"});
  expectUsageError("pcl_cad_simulate", {"-renderer", "opengl"}, {"'opengl' is not one of software or vtk"});
}

TEST_F(CommandLines, SimulateWritesASceneWithObjectsByItsName)
{
  expectUsageError("pcl_cad_simulate", {"-sequence", "objects4"}, {"did you mean objects3?"});
  const ProgramRun result = run(
      "pcl_cad_simulate", {"-sequence", "objects3", "-sensor", "ideal", "-frame_scale", "0.03", "-out", path("scene")});
  ASSERT_EQ(result.status, 0) << result.err;
  for (const std::string& name : std::vector<std::string>{"bunny", "castle", "cube"}) {
    EXPECT_TRUE(contains(result.out, "object " + name)) << result.out;
    EXPECT_TRUE(std::filesystem::exists(path("scene/objects3_ideal/objects/" + name + ".ply"))) << name;
  }
  EXPECT_TRUE(std::filesystem::exists(path("scene/objects3_ideal/objects.txt")));

  // The folder tracked as it is, with the support plane found on the table, and no pose reported tracking while
  // wrong.
  const ProgramRun tracked = run("pcl_cad_track", {"-sequence", path("scene/objects3_ideal"), "-renderer", "software",
                                                   "-support_plane", "auto", "-out", path("scene_track")});
  ASSERT_EQ(tracked.status, 0) << tracked.err;
  EXPECT_TRUE(contains(tracked.out, "3 objects tracked together")) << tracked.out;
  EXPECT_TRUE(contains(tracked.out, "support plane: found on frame 0 (RANSAC, ")) << tracked.out;
  const std::string plane = lineStartingWith(tracked.out, "support plane: found on frame 0");
  const std::size_t rendered = plane.find("rendered on ");
  ASSERT_NE(rendered, std::string::npos) << plane;
  const int frames = std::stoi(plane.substr(rendered + 12));
  EXPECT_EQ(frames, 5) << plane; // every frame (at -frame_scale 0.03 the camera jumps too far between frames for the
                                 // objects or the plane to follow it: refits are test_support_plane's)
  for (const std::string& object : std::vector<std::string>{"bunny", "castle"})
    EXPECT_TRUE(contains(tracked.out, "object " + object)) << tracked.out;
  EXPECT_FALSE(contains(tracked.out, "of the truth: 1")) << tracked.out;
  EXPECT_FALSE(contains(tracked.out, "of the truth (ADD-S, symmetric): 1")) << tracked.out;
}

TEST_F(CommandLines, BenchmarksCheckTheirOptions)
{
  expectUsageError("pcl_cad_benchmark_renderer", {"-frame", "10"}, {"did you mean -frames?"});
  expectUsageError("pcl_cad_benchmark_renderer", {"-frames", "3"}, {"-frames must be at least 5"});
  expectUsageError("pcl_cad_benchmark_tracking", {"-frames", "ten"}, {"-frames: 'ten' is not a number"});
  expectUsageError("pcl_cad_benchmark_basin", {"-trials", "1.5"}, {"-trials: '1.5' is not a whole number"});
  expectUsageError("pcl_cad_benchmark_basin", {"-stock_level", "3"}, {"-stock_level must be between 0 and 2"});
  expectUsageError("pcl_cad_benchmark_basin", {"-defaults_only", "-stock_level", "1"},
                   {"-stock_level applies to the stock PCL rows"});
  expectUsageError("pcl_cad_benchmark_init", {"-method", "fpfh_ransac", "-rolls", "4"},
                   {"-rolls applies to -method view_templates only"});
  expectUsageError("pcl_cad_benchmark_init", {"-rolls", "4", "-attempts", "3"},
                   {"-attempts applies to -method fpfh_ransac only"});
  expectUsageError("pcl_cad_benchmark_init", {"-candidates", "60"}, {"-ranked_candidates 48 is fewer"});
  expectUsageError("pcl_cad_benchmark_loss", {"-no_relocalize", "-relocalize_uncertain", "1"},
                   {"which -no_relocalize turns off"});
  expectUsageError("pcl_cad_benchmark_normals", {"-smoothing", "2"}, {"-smoothing must be at least 3"});
  expectUsageError("pcl_cad_benchmark_raw_normals", {"-sensor", "sr3000"}, {"did you mean sr300?"});
  expectUsageError("pcl_cad_benchmark_simulated", {"-threads", "-1"}, {"-threads must be at least 1"});
  expectUsageError("pcl_cad_check_castle_simu", {"-frames", "some"}, {"neither first, all nor"});
  expectUsageError("pcl_cad_check_castle_simu", {"-frames", "0,x"}, {"'x' (item 2 of 0,x)"});
}

TEST_F(CommandLines, CheckCastleSimuRefusesFramesBeyondTheDataset)
{
  if (!std::filesystem::exists(castle_simu_root))
    GTEST_SKIP() << "visp-images-data is not installed";
  expectUsageError("pcl_cad_check_castle_simu", {"-frames", "0,40"}, {"frame 40 is beyond the dataset's last, 39"});
}

// ---------------------------------------------------------------------------------------------------------------
// The documented commands (README.md, docs/*.md) still parse

TEST_F(CommandLines, DocumentedCommandsParse)
{
  // Long-running commands as the documentation gives them, with the probe appended: the program must get past
  // every documented option and stop only at the probe.
  const std::string simulated = "out/simulated/";
  const std::vector<std::vector<std::string>> documented = {
      {"pcl_cad_track"},
      {"pcl_cad_track", "-least_squares"},
      {"pcl_cad_track", "-bilateral"},
      {"pcl_cad_track", "-method", "frame_to_frame", "-bilateral"},
      {"pcl_cad_track", "-iterations", "1,1,1"},
      {"pcl_cad_track", "-least_squares", "-iterations", "1,1,1"},
      {"pcl_cad_track", "-model", ".../chateau.wrl", "-model",
       ".../cube.cao@-1,0,0,-0.2,0,0,1,0.12,0,1,0,-0.15,0,0,0,1"},
      {"pcl_cad_track", "-corrected_gt"},
      {"pcl_cad_track", "-renderer", "software", "-threads", "1"},
      {"pcl_cad_track", "-sequence", "castel", "-renderer", "software"},
      {"pcl_cad_track", "-sequence", simulated + "seq1.1_kinect_v1", "-renderer", "software"},
      {"pcl_cad_track", "-sequence", simulated + "cube_kinect_v1", "-renderer", "software", "-no_auto_init"},
      {"pcl_cad_track", "-sequence", simulated + "bunny_kinect_v1", "-renderer", "software"},
      {"pcl_cad_track", "-sequence", simulated + "seq1.1_ideal", "-renderer", "software"},
      {"pcl_cad_track", "-windows", "0,0,0"},
      {"pcl_cad_track", "-sequence", "FOLDER", "-object", "mug=mug.ply", "-initial_pose", "mug=0.05,0,0.6,0,0,0",
       "-object", "box=box.stl", "-initial_pose", "box=-0.1,0.02,0.7,0,0.3,0"},
      {"pcl_cad_track", "-sequence", "castel"},
      {"pcl_cad_track", "-sequence", "castel", "-iterations", "1,1,1"},
      {"pcl_cad_track", "-sequence", "castel", "-least_squares"},
      {"pcl_cad_track", "-sequence", "castel", "-undistort"},
      {"pcl_cad_track", "-no_reset"},
      {"pcl_cad_track", "-free_space", "0.05"},
      {"pcl_cad_render", "-model", "/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu/Models/chateau.cao",
       "-model",
       "/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu/Models/"
       "cube.cao@-1,0,0,-0.2,0,0,1,0.12,0,1,0,-0.15,0,0,0,1",
       "-intrinsics", "datasets/castle_simu/depth_camera.yaml", "-pose_file",
       "/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu/CameraPose/Camera_001.txt", "-out", "castle"},
      {"pcl_cad_simulate"},
      {"pcl_cad_simulate", "-sequence", "seq1.1", "-sensor", "ideal"},
      {"pcl_cad_simulation_realism"},
      {"pcl_cad_check_castle_simu", "-frames", "all"},
      {"pcl_cad_benchmark_renderer"},
      {"pcl_cad_benchmark_normals", "-frames", "20"},
      {"pcl_cad_benchmark_tracking", "-frames", "40", "-stock_frames", "5"},
      {"pcl_cad_benchmark_simulated"},
      {"pcl_cad_benchmark_basin"},
      {"pcl_cad_benchmark_basin", "-defaults_only"},
      {"pcl_cad_benchmark_raw_normals"},
      {"pcl_cad_benchmark_raw_normals", "-step", "5"},
      {"pcl_cad_benchmark_init", "-sequences",
       "castle-simu,castel,out/simulated/seq1.1_kinect_v1,out/simulated/seq3.1_kinect_v1,out/simulated/"
       "seq2.1_kinect_v1,out/simulated/bunny_realsense_d435,out/simulated/castle_kinect_v1,out/simulated/"
       "castle_realsense_d435,out/simulated/cube_kinect_v1,out/simulated/cube_realsense_d435",
       "-every", "5"},
      {"pcl_cad_benchmark_loss"},
      {"pcl_cad_benchmark_loss", "-no_relocalize"},
      {"pcl_cad_benchmark_loss", "-relocalize_uncertain", "1", "-sequences", simulated + "seq1.1_kinect_v1"},
  };
  for (const std::vector<std::string>& command : documented) {
    std::vector<std::string> arguments(command.begin() + 1, command.end());
    arguments.push_back("PROBE_AFTER_THE_DOCUMENTED_OPTIONS");
    expectUsageError(command.front(), arguments, {"unexpected argument 'PROBE_AFTER_THE_DOCUMENTED_OPTIONS'"});
  }
}

// ---------------------------------------------------------------------------------------------------------------
// The parser itself (examples/command_line.h), for what the programs cannot show quickly

CommandLine
commandLine(std::vector<std::string> words)
{
  static std::vector<std::vector<std::string>> keep; // the CommandLine copies the words; argv only needs to live
  words.insert(words.begin(), "program");
  keep.push_back(words);
  std::vector<const char*> argv;
  for (const std::string& word : keep.back())
    argv.push_back(word.c_str());
  return CommandLine(static_cast<int>(argv.size()), argv.data(), "program");
}

std::string
usageMessage(const std::function<void()>& parse)
{
  try {
    parse();
  } catch (const UsageError& error) {
    return error.what();
  }
  return "";
}

TEST(CommandLineParser, ReadsNumbersCompletely)
{
  const Quantity metres = Quantity{"metres", "0.05"};
  for (const char* good : {"0.05", "+0.05", "-0.05", ".5", "5e-2", "1E3", "0"}) {
    CommandLine line = commandLine({"-d", good});
    double value = -1.0;
    EXPECT_EQ(usageMessage([&] { line.value("-d", value, metres); }), "") << good;
  }
  for (const char* bad : {"5cm", "1e", "", " 5", "5 ", "0x10", "++5", "1,5", "nan", "inf", "-inf", "1e400", "five"}) {
    CommandLine line = commandLine({"-d", bad});
    double value = -1.0;
    const std::string message = usageMessage([&] { line.value("-d", value, metres); });
    EXPECT_TRUE(contains(message, "-d: '" + std::string(bad) + "'")) << bad << ": " << message;
    EXPECT_EQ(value, -1.0) << bad;
  }
  CommandLine whole = commandLine({"-n", "2147483648"});
  int n = 0;
  EXPECT_TRUE(contains(usageMessage([&] { whole.value("-n", n, Quantity{"a count", "3"}); }), "too large"));
  CommandLine fraction = commandLine({"-n", "1e3"});
  EXPECT_TRUE(contains(usageMessage([&] { fraction.value("-n", n, Quantity{"a count", "3"}); }), "whole number"));
}

TEST(CommandLineParser, ListsAcceptTheirRangeOfCounts)
{
  CommandLine line = commandLine({"-frames", "0,4,7"});
  std::vector<int> frames;
  EXPECT_EQ(usageMessage([&] { line.list("-frames", frames, ListShape::atLeast(1, "frames"), Quantity{"a frame"}); }),
            "");
  EXPECT_EQ(frames, (std::vector<int>{0, 4, 7}));
  line.finish();
  CommandLine too_few = commandLine({"-k", "1,2"});
  std::vector<double> k;
  EXPECT_EQ(usageMessage([&] {
              too_few.list("-k", k, ListShape{3, 5, "numbers", ""}, Quantity{"a number"});
            }),
            "-k needs 3 to 5 numbers, got 2: 1,2");
}

TEST(CommandLineParser, NegativeNumbersAreValuesAndRepeatableOptionsKeepTheirOrder)
{
  CommandLine line = commandLine({"-model", "a.ply", "-pp_shift", "-0.5", "-model", "b.ply", "-pose", "-1,0,0.5"});
  double shift = 0.0;
  std::string pose;
  EXPECT_EQ(line.texts("-model", "a model"), (std::vector<std::string>{"a.ply", "b.ply"}));
  line.value("-pp_shift", shift, Quantity{"pixels"});
  line.text("-pose", pose, "a pose");
  EXPECT_EQ(shift, -0.5);
  EXPECT_EQ(pose, "-1,0,0.5");
  EXPECT_EQ(usageMessage([&] { line.finish(); }), "");
}

TEST(CommandLineParser, SuggestsOnlyNearOptions)
{
  CommandLine line = commandLine({"-xyz"});
  line.flag("-sequence");
  line.flag("-frames");
  EXPECT_EQ(usageMessage([&] { line.finish(); }), "unknown option -xyz");
  CommandLine swapped = commandLine({"-fraems"});
  swapped.flag("-sequence");
  swapped.flag("-frames");
  EXPECT_EQ(usageMessage([&] { swapped.finish(); }), "unknown option -fraems; did you mean -frames?");
}

} // namespace
