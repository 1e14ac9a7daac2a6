# renderer/gl: filled in later
