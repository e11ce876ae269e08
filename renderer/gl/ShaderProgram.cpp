#include "renderer/gl/ShaderProgram.h"

#include "renderer/gl/GlError.h"

#include <algorithm>

namespace glyphcast::gl {

std::string_view embeddedShaderTable(std::string_view fileName);  // generated
std::vector<std::string> embeddedShaderTableNames();               // generated

std::string_view embeddedShader(std::string_view fileName) { return embeddedShaderTable(fileName); }
std::vector<std::string> embeddedShaderNames() { return embeddedShaderTableNames(); }

namespace {

GLenum stageOf(const std::string& file) {
    if (file.ends_with(".vert")) return GL_VERTEX_SHADER;
    if (file.ends_with(".frag")) return GL_FRAGMENT_SHADER;
    if (file.ends_with(".comp")) return GL_COMPUTE_SHADER;
    throw GlError("shader file " + file + " has no known stage suffix (.vert, .frag, .comp)");
}

std::string expandIncludes(std::string_view text, const std::string& file, int depth) {
    if (depth > 8) throw GlError("shader " + file + ": #include nested too deep");
    std::string out;
    std::size_t pos = 0;
    while (pos < text.size()) {
        std::size_t nl = text.find('\n', pos);
        if (nl == std::string_view::npos) nl = text.size();
        const std::string_view line = text.substr(pos, nl - pos);
        if (line.starts_with("#include \"")) {
            const std::size_t end = line.find('"', 10);
            const std::string name(line.substr(10, end - 10));
            const std::string_view included = embeddedShader(name);
            if (included.empty()) throw GlError("shader " + file + " includes unknown file " + name);
            out += expandIncludes(included, name, depth + 1);
        } else {
            out.append(line);
        }
        out += '\n';
        pos = nl + 1;
    }
    return out;
}

} // namespace

std::string preprocessedShader(const std::string& file, const std::string& defines) {
    const std::string_view text = embeddedShader(file);
    if (text.empty()) throw GlError("no embedded shader named " + file);
    return "#version 450 core\n" + defines + "\n#line 1\n" + expandIncludes(text, file, 0);
}

Program buildProgram(const std::vector<std::string>& files, const std::string& defines) {
    Program program = Program::create();
    std::vector<Shader> shaders;
    for (const std::string& file : files) {
        const std::string source = preprocessedShader(file, defines);
        Shader shader(glCreateShader(stageOf(file)));
        const char* text = source.c_str();
        glShaderSource(shader.id(), 1, &text, nullptr);
        glCompileShader(shader.id());
        GLint ok = 0;
        glGetShaderiv(shader.id(), GL_COMPILE_STATUS, &ok);
        if (!ok) {
            GLint length = 0;
            glGetShaderiv(shader.id(), GL_INFO_LOG_LENGTH, &length);
            std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
            glGetShaderInfoLog(shader.id(), length, nullptr, log.data());
            throw GlError("shader " + file + " does not compile:\n" + log);
        }
        glAttachShader(program.id(), shader.id());
        shaders.push_back(std::move(shader));
    }
    glLinkProgram(program.id());
    GLint ok = 0;
    glGetProgramiv(program.id(), GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint length = 0;
        glGetProgramiv(program.id(), GL_INFO_LOG_LENGTH, &length);
        std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
        glGetProgramInfoLog(program.id(), length, nullptr, log.data());
        std::string names;
        for (const std::string& f : files) names += f + " ";
        throw GlError("program " + names + "does not link:\n" + log);
    }
    for (const Shader& s : shaders) glDetachShader(program.id(), s.id());
    return program;
}

Buffer makeBuffer(const void* data, GLsizeiptr bytes, GLbitfield flags) {
    Buffer b = Buffer::create();
    glNamedBufferStorage(b.id(), std::max<GLsizeiptr>(bytes, 1), data, flags);
    return b;
}

} // namespace glyphcast::gl