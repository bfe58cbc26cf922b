grain_add_test(grain_io_tests
  SOURCES
    atomic_file_test.cpp
# --- mesh io (begin)
    stl_reader_test.cpp
    stl_ascii_reader_test.cpp
    ply_reader_test.cpp
    obj_reader_test.cpp
    mesh_reader_test.cpp
    mesh_truncation_test.cpp
    mesh_formats_agree_test.cpp
    mesh_real_files_test.cpp
    stl_writer_test.cpp
    ply_writer_test.cpp
# --- mesh io (end)
# --- height-map io (begin)
    height_map_io_test.cpp
  # The test writes its own images with the libraries; LIBS/SOURCES values accumulate in grain_add_test.
  LIBS OpenEXR::OpenEXR PNG::PNG JPEG::JPEG TIFF::TIFF
  SOURCES
# --- height-map io (end)
  LIBS grain::io grain_openmesh)
