# Test plugins: see helper
add_custom_target(test_plugins)
