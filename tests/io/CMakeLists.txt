grain_add_test(grain_io_tests
  SOURCES
    atomic_file_test.cpp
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
    height_map_io_test.cpp
    x3p_test.cpp
    png_writer_test.cpp
    swatch_io_test.cpp
    fuzz_corpus_test.cpp
  # The height-map tests write their own images with the libraries (and X3P archives with libzip); the real-file
  # tests compare with OpenMesh.
  LIBS grain::io grain_openmesh OpenEXR::OpenEXR PNG::PNG JPEG::JPEG TIFF::TIFF PkgConfig::LIBZIP
  PCH <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>)
