// pty_run OUT CMD ARGS...: runs CMD with stdin, stdout and stderr on a new
// pseudo-terminal and copies what it writes there to the file OUT; exits with
// CMD's status. For the progress-line tests (tests/progress_tty.sh): the line
// is drawn only when stderr is a terminal.
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: pty_run OUT CMD [ARGS...]\n");
    return 2;
  }
  std::FILE* out = std::fopen(argv[1], "wb");
  if (!out) return std::perror(argv[1]), 2;
  int master = -1;
  winsize ws{};
  ws.ws_row = 40, ws.ws_col = 200;
  const pid_t pid = forkpty(&master, nullptr, nullptr, &ws);
  if (pid < 0) return std::perror("forkpty"), 2;
  if (pid == 0) {
    execvp(argv[2], argv + 2);
    std::perror(argv[2]);
    _exit(127);
  }
  char buf[4096];
  for (;;) {
    const ssize_t n = read(master, buf, sizeof buf);
    if (n > 0) {
      std::fwrite(buf, 1, static_cast<size_t>(n), out);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;  // EOF, or EIO once the child has closed the terminal
  }
  int status = 0;
  waitpid(pid, &status, 0);
  std::fclose(out);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
