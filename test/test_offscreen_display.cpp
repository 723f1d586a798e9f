// The Xvfb display the renderer starts for itself when no DISPLAY is set, and stops when done.
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/renderer/offscreen_display.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <cstdlib>
#include <cstring>
#include <string>

#include <chrono>
#include <csignal>
#include <fstream>
#include <thread>
#include <vector>

#include <cerrno>

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace pcl::cad_tracking;

namespace {

bool
socketExists(const std::string& display_name)
{
  struct stat info;
  return stat(("/tmp/.X11-unix/X" + display_name.substr(1)).c_str(), &info) == 0;
}

/** An X server started from the outside (as a desktop session or a CI job would), stopped by the destructor. */
struct OuterXvfb
{
  std::string name; // ":N"; empty when it did not start
  int pid = 0;

  explicit OuterXvfb(const std::string& extra_arguments)
  {
    const std::string scratch = ::testing::TempDir() + "outer_xvfb_" + std::to_string(getpid()) + "_" +
                                std::to_string(counter()++);
    std::remove((scratch + ".number").c_str());
    std::remove((scratch + ".pid").c_str());
    const std::string command = "Xvfb -displayfd 3 -nolisten tcp " + extra_arguments + " 3>" + scratch +
                                ".number 2>/dev/null & echo $! >" + scratch + ".pid";
    if (std::system(command.c_str()) != 0)
      return;
    std::string number;
    for (int attempt = 0; attempt < 100 && number.empty(); ++attempt) {
      std::ifstream file(scratch + ".number");
      std::getline(file, number);
      if (number.empty())
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::ifstream(scratch + ".pid") >> pid;
    std::remove((scratch + ".number").c_str());
    std::remove((scratch + ".pid").c_str());
    if (!number.empty())
      name = ":" + number;
  }
  ~OuterXvfb()
  {
    if (pid > 0) {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
    }
  }
  static int& counter()
  {
    static int value = 0;
    return value;
  }
};

/** How a child process that ran `body` ended: "exit N" or "signal N" (SIGABRT is 6), and what it wrote. */
struct ChildOutcome
{
  std::string how;
  std::string message;
};

/** A forked child running `body` with DISPLAY set to `display`, so that a VTK abort() ends the child, not the test;
 * it writes what body returns to a pipe and exits 0. Forked from the main thread only: a child forked while another
 * thread holds an allocator lock (ASan's, glibc's) deadlocks. */
struct Child
{
  pid_t pid = -1;
  int read_fd = -1;
};

Child
startWithDisplay(const std::string& display, const std::function<std::string()>& body)
{
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0)
    return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(pipe_fds[0]);
    setenv("DISPLAY", display.c_str(), 1);
    std::string message;
    try {
      message = body();
    } catch (const std::exception& error) {
      message = std::string("exception: ") + error.what();
    }
    if (write(pipe_fds[1], message.data(), message.size()) < 0)
      _exit(3);
    _exit(0);
  }
  close(pipe_fds[1]);
  return {pid, pipe_fds[0]};
}

ChildOutcome
finish(const Child& child)
{
  if (child.pid < 0)
    return {"fork or pipe failed", ""};
  std::string message;
  char buffer[512];
  ssize_t n = 0;
  while ((n = read(child.read_fd, buffer, sizeof(buffer))) > 0)
    message.append(buffer, static_cast<std::size_t>(n));
  close(child.read_fd);
  int status = 0;
  waitpid(child.pid, &status, 0);
  if (WIFSIGNALED(status))
    return {"signal " + std::to_string(WTERMSIG(status)), message};
  return {"exit " + std::to_string(WEXITSTATUS(status)), message};
}

ChildOutcome
runWithDisplay(const std::string& display, const std::function<std::string()>& body)
{
  return finish(startWithDisplay(display, body));
}

/** Renders a box once with a VTK renderer of its own; "rendered N pixels". */
std::string
renderABoxOnce()
{
  DepthRenderer renderer(DepthRendererBackend::VTK_OPENGL);
  CameraIntrinsics intrinsics;
  intrinsics.fx = intrinsics.fy = 100.0;
  intrinsics.cx = 31.5;
  intrinsics.cy = 23.5;
  intrinsics.width = 64;
  intrinsics.height = 48;
  renderer.setIntrinsics(intrinsics);
  renderer.setModel(makeBoxMesh(Eigen::Vector3d(-0.1, -0.1, -0.1), Eigen::Vector3d(0.1, 0.1, 0.1)));
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  camera_from_model.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  const DepthFrame depth = renderer.render(camera_from_model);
  int covered = 0;
  for (float value : depth.depth_m)
    covered += std::isfinite(value) ? 1 : 0;
  return "rendered " + std::to_string(covered) + " pixels";
}

/** A display number no server listens on. */
std::string
unusedDisplayName()
{
  for (int number = 917; number < 999; ++number)
    if (!socketExists(":" + std::to_string(number)))
      return ":" + std::to_string(number);
  return ":999";
}

} // namespace

// VTK 9.1 answers a display it cannot open, or one without GLX, with abort() (vtkXOpenGLRenderWindow: "bad X server
// connection. DISPLAY=... Aborting."; "Could not find a decent config" then a crash): the whole process gone, a test
// suite's neighbours with it. The library checks the display first and says what is wrong.

TEST(OffscreenDisplay, AnUnreachableDisplayIsAnErrorNamingItNotAnAbort)
{
  const std::string name = unusedDisplayName();
  const ChildOutcome outcome = runWithDisplay(name, renderABoxOnce);
  EXPECT_EQ(outcome.how, "exit 0") << outcome.message; // before: signal 6 (SIGABRT)
  EXPECT_NE(outcome.message.find("exception: "), std::string::npos) << outcome.message;
  EXPECT_NE(outcome.message.find("cannot connect to the X display '" + name + "'"), std::string::npos)
      << outcome.message;
  EXPECT_NE(outcome.message.find("software"), std::string::npos) << "the way out is named: " << outcome.message;
}

TEST(OffscreenDisplay, ADisplayWithoutGlxIsAnErrorNotAnAbort)
{
  const OuterXvfb server("-extension GLX");
  ASSERT_FALSE(server.name.empty()) << "Xvfb without GLX did not start";
  const ChildOutcome outcome = runWithDisplay(server.name, renderABoxOnce);
  EXPECT_EQ(outcome.how, "exit 0") << outcome.message; // before: signal 6
  EXPECT_NE(outcome.message.find("has no GLX extension"), std::string::npos) << outcome.message;
  EXPECT_NE(outcome.message.find(server.name), std::string::npos) << outcome.message;
}

TEST(OffscreenDisplay, AServerThatResetsWhenItsLastClientLeavesServesEveryRenderer)
{
  // A plain Xvfb (no -noreset) resets whenever its last client disconnects and refuses connections meanwhile; a
  // renderer created just then made VTK abort. Two processes each create, use and destroy 25 renderers in a row.
  const OuterXvfb server("-screen 0 640x480x24");
  ASSERT_FALSE(server.name.empty()) << "Xvfb did not start";
  const auto many = [] {
    std::string last;
    for (int i = 0; i < 25; ++i) {
      last = renderABoxOnce();
      if (last != "rendered 484 pixels")
        return "renderer " + std::to_string(i) + ": " + last;
    }
    return last;
  };
  const Child first_child = startWithDisplay(server.name, many);
  const Child second_child = startWithDisplay(server.name, many);
  const ChildOutcome first = finish(first_child);
  const ChildOutcome second = finish(second_child);
  EXPECT_EQ(first.how, "exit 0") << first.message;
  EXPECT_EQ(first.message, "rendered 484 pixels");
  EXPECT_EQ(second.how, "exit 0") << second.message;
  EXPECT_EQ(second.message, "rendered 484 pixels");
}

TEST(OffscreenDisplay, AServerThatClosesAConnectionItJustAcceptedIsAnErrorNotASigpipe)
{
  // The race behind a CI failure (a child of the test above ended by signal 13): a resetting server accepts our
  // socket and closes it between xcb's poll() and its write of the connection setup; that write raised SIGPIPE,
  // which ends the process. Made deterministic here: a socket of our own stands for the server and shuts its reading
  // side, and XAUTHORITY names a FIFO, which xcb reads between connect() and that first write, released only after.
  const std::string name = unusedDisplayName();
  const std::string socket_path = "/tmp/.X11-unix/X" + name.substr(1);
  const std::string fifo_path = ::testing::TempDir() + "xauthority_fifo_" + std::to_string(getpid());
  mkdir("/tmp/.X11-unix", 01777);
  std::remove(fifo_path.c_str());
  ASSERT_EQ(mkfifo(fifo_path.c_str(), 0600), 0) << fifo_path << ": " << std::strerror(errno);
  const int listener = socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof(address.sun_path), "%s", socket_path.c_str());
  ASSERT_EQ(bind(listener, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0)
      << socket_path << ": " << std::strerror(errno);
  ASSERT_EQ(listen(listener, 8), 0);

  const Child child = startWithDisplay(name, [fifo_path] {
    setenv("XAUTHORITY", fifo_path.c_str(), 1);
    std::string result;
    try {
      result = "connected to " + OffscreenDisplay::acquire()->name();
    } catch (const std::exception& error) {
      result = std::string("exception: ") + error.what();
    }
    // The thread's signal mask is as it was, and no SIGPIPE is left pending for the program to receive later.
    sigset_t blocked;
    sigset_t pending;
    pthread_sigmask(SIG_BLOCK, nullptr, &blocked);
    sigpending(&pending);
    if (sigismember(&blocked, SIGPIPE) == 1)
      result += "; SIGPIPE left blocked";
    if (sigismember(&pending, SIGPIPE) == 1)
      result += "; SIGPIPE left pending";
    return result;
  });
  std::vector<int> accepted;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  bool child_done = false;
  while (!child_done && std::chrono::steady_clock::now() < deadline) {
    pollfd watched[2] = {{listener, POLLIN, 0}, {child.read_fd, POLLIN, 0}};
    if (poll(watched, 2, 100) <= 0)
      continue;
    if (watched[1].revents != 0) {
      child_done = true; // it wrote its result or ended
      continue;
    }
    const int connection = accept(listener, nullptr, nullptr);
    if (connection < 0)
      continue;
    // Refuse to read from it: the client's next write fails (EPIPE, and SIGPIPE) while its poll() still reports the
    // socket writable and nothing to read, which is what a close just after xcb's poll() looks like to xcb.
    shutdown(connection, SHUT_RD);
    accepted.push_back(connection);
    // Let xcb's read of the authority file finish (EOF: no cookie), so that it goes on to write to the closed socket.
    for (int attempt = 0; attempt < 200; ++attempt) {
      const int writer = open(fifo_path.c_str(), O_WRONLY | O_NONBLOCK);
      if (writer >= 0) {
        close(writer);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5)); // ENXIO: the reader has not opened it yet
    }
  }
  if (!child_done)
    kill(child.pid, SIGKILL);
  const ChildOutcome outcome = finish(child);
  for (const int connection : accepted)
    close(connection);
  close(listener);
  std::remove(socket_path.c_str());
  std::remove(fifo_path.c_str());

  ASSERT_TRUE(child_done) << "the child hung";
  EXPECT_GE(accepted.size(), 2u) << "retried";
  EXPECT_EQ(outcome.how, "exit 0") << outcome.message; // before: signal 13 (SIGPIPE)
  EXPECT_NE(outcome.message.find("cannot connect to the X display '" + name + "'"), std::string::npos)
      << outcome.message;
  EXPECT_EQ(outcome.message.find("SIGPIPE"), std::string::npos) << outcome.message;
}

TEST(OffscreenDisplay, StartsXvfbWithoutADisplayAndStopsItAfterTheLastHolder)
{
  const char* outer = std::getenv("DISPLAY");
  if (outer != nullptr && outer[0] != '\0')
    GTEST_SKIP() << "a DISPLAY is set (" << outer << "); this test is about running without one";

  std::string name;
  {
    OffscreenDisplay::Ptr first = OffscreenDisplay::acquire();
    ASSERT_TRUE(first->ownsServer());
    name = first->name();
    ASSERT_EQ(name.front(), ':');
    ASSERT_NE(std::getenv("DISPLAY"), nullptr);
    EXPECT_EQ(std::string(std::getenv("DISPLAY")), name);
    EXPECT_TRUE(socketExists(name));
    // A second holder shares the same server instead of starting another.
    OffscreenDisplay::Ptr second = OffscreenDisplay::acquire();
    EXPECT_EQ(first.get(), second.get());
  }
  // Stopped and cleaned up: DISPLAY restored to unset, the server's socket gone.
  EXPECT_EQ(std::getenv("DISPLAY"), nullptr);
  EXPECT_FALSE(socketExists(name));
}

TEST(OffscreenDisplay, UsesAnExistingDisplayWithoutStartingAServer)
{
  const char* outer = std::getenv("DISPLAY");
  if (outer != nullptr && outer[0] != '\0') {
    EXPECT_FALSE(OffscreenDisplay::acquire()->ownsServer());
    return;
  }
  // An X server from the outside, as a desktop session would provide one.
  OuterXvfb server("");
  ASSERT_FALSE(server.name.empty()) << "the outer Xvfb did not start";
  const std::string number = server.name.substr(1);
  setenv("DISPLAY", server.name.c_str(), 1);
  {
    OffscreenDisplay::Ptr display = OffscreenDisplay::acquire();
    EXPECT_FALSE(display->ownsServer());
    EXPECT_EQ(display->name(), ":" + number);
  }
  // Not ours, so left alone: DISPLAY and the server survive the release.
  ASSERT_NE(std::getenv("DISPLAY"), nullptr);
  EXPECT_EQ(std::string(std::getenv("DISPLAY")), ":" + number);
  EXPECT_TRUE(socketExists(":" + number));
  unsetenv("DISPLAY");
}

TEST(OffscreenDisplay, AKilledToolLeavesNoServerBehind)
{
  const char* outer = std::getenv("DISPLAY");
  if (outer != nullptr && outer[0] != '\0')
    GTEST_SKIP() << "a DISPLAY is set; this test is about the Xvfb the library starts";
  int name_pipe[2];
  ASSERT_EQ(pipe(name_pipe), 0);
  const pid_t tool = fork();
  ASSERT_GE(tool, 0);
  if (tool == 0) {
    // The "tool": starts its display, reports it, then waits to be killed without any chance to clean up.
    const OffscreenDisplay::Ptr display = OffscreenDisplay::acquire();
    const std::string name = display->name() + "\n";
    if (write(name_pipe[1], name.data(), name.size()) < 0)
      _exit(2);
    pause();
    _exit(0);
  }
  close(name_pipe[1]);
  char buffer[32] = {};
  const ssize_t n = read(name_pipe[0], buffer, sizeof(buffer) - 1);
  close(name_pipe[0]);
  ASSERT_GT(n, 1);
  const std::string name(buffer, static_cast<std::size_t>(n - 1));
  EXPECT_TRUE(socketExists(name));
  kill(tool, SIGKILL);
  waitpid(tool, nullptr, 0);
  bool gone = false;
  for (int attempt = 0; attempt < 50 && !gone; ++attempt) {
    gone = !socketExists(name);
    if (!gone)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(gone) << "Xvfb on " << name << " outlived the killed tool";
}
