#pragma once

// One function per `sfvo_bench <name>` subcommand; each parses its own flags and prints figures.

namespace sfvo::bench {

int run_pnp(int argc, char** argv);
int run_match(int argc, char** argv);
int run_loader(int argc, char** argv);

}  // namespace sfvo::bench
