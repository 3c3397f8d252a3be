#pragma once
// OpenGL 3.3 core entry points for our own GL calls (Mesa/GLVND export the core symbols directly).
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
