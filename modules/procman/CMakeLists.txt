# evp_procman: a procman-compatible deputy and sheriff (../shared/specs/procman.md).
# Config parser, exec splitting and run-id rules are pure; deputy_core / sheriff_core hold the
# state without LCM; deputy / sheriff wire them to the PM_* channels.
evp_add_library(evp_procman
  SOURCES src/config.cc src/exec_split.cc src/run_id.cc src/process.cc src/deputy_core.cc
          src/deputy.cc src/sheriff_core.cc src/sheriff.cc src/lcm_url.cc
  LINKS evp_common evp_lcmtypes
  PRIVATE_LINKS util)
evp_add_app(evp-deputy SOURCES apps/deputy_main.cc LINKS evp_procman)
evp_add_app(evp-sheriff SOURCES apps/sheriff_main.cc LINKS evp_procman)
