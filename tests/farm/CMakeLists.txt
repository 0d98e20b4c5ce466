# hbig assemble and hbig farm: the tiles of a render against the whole
# render (assemble, labels unit and badinput), and shots through a Slurm
# cluster (farm, label farm: CI's fifth step starts a one-node cluster with
# tools/slurm_local.sh; without one these tests skip, and fail where
# HBIG_REQUIRE_SLURM is set).
hbig_add_test_library(farm_test_support SOURCES farm_util.cpp LIBS tracer_test_support)
hbig_add_suite(farm_assemble_test SOURCES assemble_test.cpp LIBS farm_test_support LABELS "unit;badinput")
hbig_add_suite(farm_farm_test SOURCES farm_test.cpp LIBS farm_test_support LABELS farm)
