// The Dear ImGui panel of `toonface live` (see debug_panel.h).
#include <render/debug_panel.h>

#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>
#include <stdexcept>

namespace toonface {

DebugPanel::DebugPanel(GlWindow& window) : window_(window) {
  window_.make_current();
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini in the user's folder
  ImGui::StyleColorsDark();
  ImGui::GetStyle().Alpha = 0.92f;
  // install_callbacks: ImGui's GLFW callbacks chain to the window's own (its key callback keeps working).
  if (!ImGui_ImplGlfw_InitForOpenGL(window_.native_handle(), true)) {
    ImGui::DestroyContext();
    throw std::runtime_error("cannot start the debug panel: ImGui's GLFW back end does not initialise");
  }
  if (!ImGui_ImplOpenGL3_Init("#version 330 core")) {
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    throw std::runtime_error("cannot start the debug panel: ImGui's OpenGL 3 back end does not initialise");
  }
}

DebugPanel::~DebugPanel() {
  window_.make_current();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
}

bool DebugPanel::draw(PanelSettings& settings, const std::vector<std::string>& names,
                      const std::vector<float>& values, const std::vector<std::string>& status) {
  if (names.size() != values.size())
    throw std::invalid_argument("DebugPanel::draw: " + std::to_string(names.size()) + " names but " +
                                std::to_string(values.size()) + " values");
  window_.make_current();
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  bool changed = false;
  if (visible_) {
    const cv::Size fb = window_.framebuffer_size();
    ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowSize(ImVec2(300, std::max(200.0f, float(fb.height) - 16)), ImGuiCond_FirstUseEver);
    ImGui::Begin("toonface (p: panel)");
    for (const std::string& line : status) ImGui::TextUnformatted(line.c_str());
    ImGui::PushItemWidth(150);
    if (ImGui::CollapsingHeader("Weights filter (One Euro)", ImGuiTreeNodeFlags_DefaultOpen)) {
      changed |= ImGui::Checkbox("filter on", &settings.filter_on);
      changed |= ImGui::SliderFloat("min_cutoff Hz", &settings.min_cutoff, panel_limits::min_cutoff_lo,
                                    panel_limits::min_cutoff_hi, "%.2f", ImGuiSliderFlags_Logarithmic);
      changed |=
          ImGui::SliderFloat("beta", &settings.beta, panel_limits::beta_lo, panel_limits::beta_hi, "%.2f");
    }
    changed |=
        ImGui::SliderFloat("gain", &settings.gain, panel_limits::gain_lo, panel_limits::gain_hi, "%.2f");
    changed |= ImGui::Checkbox("overlay (o)", &settings.overlay);
    if (ImGui::CollapsingHeader("Weights (ARKit)", ImGuiTreeNodeFlags_DefaultOpen)) {
      ImGui::BeginChild("weights");
      for (size_t i = 0; i < names.size(); ++i) {
        ImGui::ProgressBar(std::clamp(values[i], 0.0f, 1.0f), ImVec2(110, 0), "");
        ImGui::SameLine();
        ImGui::Text("%.2f %s", double(values[i]), names[i].c_str());
      }
      ImGui::EndChild();
    }
    ImGui::PopItemWidth();
    ImGui::End();
  }
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  return changed;
}

}  // namespace toonface
