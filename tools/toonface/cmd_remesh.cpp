#include "commands.h"
namespace toonface::cli {
void add_remesh_command(CLI::App& app) { (void)app; }
}
