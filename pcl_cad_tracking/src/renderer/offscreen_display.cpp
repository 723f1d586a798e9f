#include <pcl/cad_tracking/renderer/offscreen_display.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <mutex>
#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <GL/glx.h> // after every C++ header: Xlib's macros (None, Bool, Status) would break them
#include <X11/Xlib.h>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr int kConnectRetryMs = 3000;
constexpr int kConnectRetryStepMs = 50;

/** SIGPIPE blocked for the calling thread while it lives; one raised meanwhile is taken, not delivered.
 *
 * A server without -noreset that resets just after accepting our socket closes it before xcb writes the connection
 * setup; that write then raised SIGPIPE, whose default action ends the whole process (seen once in CI: a test's child
 * gone with signal 13). Blocked, the write fails with EPIPE, XOpenDisplay returns null and is retried. A SIGPIPE
 * already pending when this starts is someone else's and is left pending. */
class SigpipeBlockedInThisThread
{
public:
  SigpipeBlockedInThisThread()
  {
    sigemptyset(&sigpipe_);
    sigaddset(&sigpipe_, SIGPIPE);
    sigset_t pending;
    sigpending(&pending);
    was_pending_ = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &sigpipe_, &previous_mask_);
  }
  ~SigpipeBlockedInThisThread()
  {
    sigset_t pending;
    sigpending(&pending);
    if (!was_pending_ && sigismember(&pending, SIGPIPE) == 1) {
      const timespec no_wait{0, 0};
      while (sigtimedwait(&sigpipe_, nullptr, &no_wait) == -1 && errno == EINTR) {
      }
    }
    pthread_sigmask(SIG_SETMASK, &previous_mask_, nullptr);
  }
  SigpipeBlockedInThisThread(const SigpipeBlockedInThisThread&) = delete;
  SigpipeBlockedInThisThread& operator=(const SigpipeBlockedInThisThread&) = delete;

private:
  sigset_t sigpipe_;
  sigset_t previous_mask_;
  bool was_pending_ = false;
};

/** XOpenDisplay, retried: a server without -noreset refuses connections for a moment while it resets, and may close
 * one it has just accepted. */
Display*
connectWithRetries(const std::string& name)
{
  for (int waited_ms = 0;; waited_ms += kConnectRetryStepMs) {
    Display* display = nullptr;
    {
      const SigpipeBlockedInThisThread quiet;
      display = XOpenDisplay(name.c_str());
    }
    if (display != nullptr)
      return display;
    if (waited_ms >= kConnectRetryMs)
      return nullptr;
    usleep(kConnectRetryStepMs * 1000);
  }
}

std::runtime_error
unreachable(const std::string& name)
{
  return std::runtime_error("OffscreenDisplay: cannot connect to the X display '" + name + "' (DISPLAY) within " +
                            std::to_string(kConnectRetryMs / 1000) +
                            " s; unset DISPLAY to let the library start its own Xvfb, or render with the software "
                            "renderer (DepthRendererBackend::SOFTWARE, -renderer software)");
}

/** What VTK's OpenGL window needs of a display, checked where a failure can still be an exception: GLX and an RGBA
 * window configuration with a depth buffer (the depth buffer is what the renderer reads). Empty when usable. */
std::string
glxProblem(Display* display)
{
  int error_base = 0;
  int event_base = 0;
  if (!glXQueryExtension(display, &error_base, &event_base))
    return "has no GLX extension, which VTK's OpenGL rendering needs";
  const int attributes[] = {GLX_DRAWABLE_TYPE, GLX_WINDOW_BIT, GLX_RENDER_TYPE, GLX_RGBA_BIT, GLX_RED_SIZE, 1,
                            GLX_GREEN_SIZE, 1, GLX_BLUE_SIZE, 1, GLX_DEPTH_SIZE, 1, 0};
  int count = 0;
  GLXFBConfig* configs = glXChooseFBConfig(display, DefaultScreen(display), attributes, &count);
  if (configs != nullptr)
    XFree(configs);
  if (configs == nullptr || count <= 0)
    return "offers no OpenGL framebuffer configuration with a depth buffer (GLX_DEPTH_SIZE >= 1)";
  return {};
}

void
closeConnection(_XDisplay* display)
{
  if (display != nullptr)
    XCloseDisplay(display);
}

std::mutex display_mutex;
std::weak_ptr<OffscreenDisplay> live_display;

constexpr int kXvfbStartTimeoutMs = 10000;

} // namespace

OffscreenDisplay::Ptr
OffscreenDisplay::acquire()
{
  std::lock_guard<std::mutex> lock(display_mutex);
  if (Ptr display = live_display.lock())
    return display;

  Ptr display(new OffscreenDisplay());
  const char* existing = std::getenv("DISPLAY");
  if (existing != nullptr && existing[0] != '\0') {
    display->name_ = existing;
    display->keeper_ = connectWithRetries(display->name_);
    if (display->keeper_ == nullptr)
      throw unreachable(display->name_);
    const std::string problem = glxProblem(display->keeper_);
    if (!problem.empty())
      throw std::runtime_error("OffscreenDisplay: the X display '" + display->name_ + "' (DISPLAY) " + problem +
                               "; unset DISPLAY to let the library start its own Xvfb, or render with the software "
                               "renderer (DepthRendererBackend::SOFTWARE, -renderer software)");
    live_display = display;
    return display;
  }

  int ready_pipe[2];
  if (pipe(ready_pipe) != 0)
    throw std::runtime_error(std::string("OffscreenDisplay: pipe() failed: ") + std::strerror(errno));
  const pid_t parent_pid = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    close(ready_pipe[0]);
    close(ready_pipe[1]);
    throw std::runtime_error(std::string("OffscreenDisplay: fork() failed: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // Child: Xvfb writes the display number it picked to the fd once it accepts connections.
    close(ready_pipe[0]);
    const std::string fd_text = std::to_string(ready_pipe[1]);
    const int dev_null = open("/dev/null", O_RDWR);
    if (dev_null >= 0) {
      dup2(dev_null, STDIN_FILENO);
      dup2(dev_null, STDOUT_FILENO);
      dup2(dev_null, STDERR_FILENO);
    }
    // Own process group, so a Ctrl-C meant for the tool does not kill the server under a live GL context; but the
    // server must not outlive a tool that is killed (a CI timeout, SIGKILL) before it can stop it: the kernel sends
    // it SIGTERM when the thread that started it ends.
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent_pid)
      _exit(1); // the parent died before prctl took effect
    execlp("Xvfb", "Xvfb", "-displayfd", fd_text.c_str(), "-screen", "0", "1280x1024x24", "-nolisten", "tcp",
           "-noreset", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(ready_pipe[1]);

  std::string number;
  pollfd poll_fd{ready_pipe[0], POLLIN, 0};
  int waited_ms = 0;
  while (waited_ms < kXvfbStartTimeoutMs) {
    const int ready = poll(&poll_fd, 1, 100);
    waited_ms += 100;
    if (ready > 0) {
      char buffer[32];
      const ssize_t n = read(ready_pipe[0], buffer, sizeof(buffer));
      if (n <= 0)
        break; // Xvfb exited (e.g. not installed) without writing a display number
      number.append(buffer, static_cast<std::size_t>(n));
      if (number.find('\n') != std::string::npos)
        break;
    }
  }
  close(ready_pipe[0]);
  while (!number.empty() && (number.back() == '\n' || number.back() == ' '))
    number.pop_back();

  if (number.empty()) {
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const bool not_found = WIFEXITED(status) && WEXITSTATUS(status) == 127;
    throw std::runtime_error(not_found ? "OffscreenDisplay: no DISPLAY is set and Xvfb is not installed "
                                         "(apt-get install xvfb, or run scripts/setup.sh)"
                                       : "OffscreenDisplay: no DISPLAY is set and Xvfb did not start within 10 s");
  }
  display->name_ = ":" + number;
  display->xvfb_pid_ = pid;
  setenv("DISPLAY", display->name_.c_str(), 1);
  // From here the destructor stops the server (and restores DISPLAY) if a check below throws.
  display->keeper_ = connectWithRetries(display->name_);
  if (display->keeper_ == nullptr)
    throw std::runtime_error("OffscreenDisplay: the Xvfb started on " + display->name_ + " accepts no connection");
  const std::string problem = glxProblem(display->keeper_);
  if (!problem.empty())
    throw std::runtime_error("OffscreenDisplay: the Xvfb started on " + display->name_ + " " + problem);
  live_display = display;
  return display;
}

OffscreenDisplay::Connection
OffscreenDisplay::openConnection() const
{
  Display* connection = connectWithRetries(name_);
  if (connection == nullptr)
    throw unreachable(name_);
  return Connection(connection, closeConnection);
}

OffscreenDisplay::~OffscreenDisplay()
{
  closeConnection(keeper_);
  if (xvfb_pid_ <= 0)
    return;
  unsetenv("DISPLAY");
  kill(xvfb_pid_, SIGTERM);
  int status = 0;
  waitpid(xvfb_pid_, &status, 0);
}

} // namespace cad_tracking
} // namespace pcl
